"""What one online LS-SVM update costs beside a full refit: the figure behind "O(n²), no refit".

For each n it fits ``LSSVMRegressor`` on n random curvatures, then times (median of
``--repeats`` runs) one ``update`` that adds sample n + 1 and one ``fit`` on the same n + 1
samples, and prints both with their ratio. The update borders H⁻¹ (O(n²)); the refit builds the
kernel matrix and factors it (O(n³)), so the ratio grows about linearly with n.

    python bench/lssvm_update.py
    python bench/lssvm_update.py --sizes 100,1000,2000 --repeats 11
"""

from __future__ import annotations

import argparse
import copy
import statistics
import time

import numpy as np

from grasplens.learn.lssvm import LSSVMRegressor


def _median_time(fn, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def _time_one(n: int, repeats: int, rng: np.random.Generator) -> tuple[float, float]:
    """Median seconds of one update at n samples and of a refit on the n + 1."""
    c = rng.uniform(0.0, 1.0 / 3.0, n + 1)
    y = np.sin(20.0 * c) + rng.normal(0.0, 0.05, n + 1)
    base = LSSVMRegressor(gamma=50.0, sigma=0.03).fit(c[:n], y[:n])
    pending = iter([copy.deepcopy(base) for _ in range(repeats)])  # each update on a fresh copy
    update = _median_time(lambda: next(pending).update(c[n], y[n]), repeats)
    refit = _median_time(lambda: LSSVMRegressor(gamma=50.0, sigma=0.03).fit(c, y), repeats)
    return update, refit


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", default="100,1000", help="comma-separated n (default 100,1000)")
    parser.add_argument("--repeats", type=int, default=7, help="runs per timing (median)")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    rng = np.random.default_rng(args.seed)
    print(f"{'n':>6} {'update (ms)':>12} {'refit (ms)':>12} {'refit/update':>13}")
    for n in (int(s) for s in args.sizes.split(",")):
        update, refit = _time_one(n, args.repeats, rng)
        print(f"{n:>6} {update * 1e3:>12.3f} {refit * 1e3:>12.3f} {refit / update:>13.1f}")


if __name__ == "__main__":
    main()

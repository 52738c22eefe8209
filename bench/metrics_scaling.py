"""How the visual metrics' cost grows with the number of contacts: the figure behind "O(n log n)".

For n contacts (random pixel positions, and pixel clicks with many repeats), it times
``visual_quality`` (grasp polygon, Q1-Q3) and ``finger_centroids`` (n fingers, two contacts each),
median of ``--repeats`` runs, and prints each time beside the time n log n predicts from the
smallest n. A ratio near 1 at the largest n is n log n growth; a quadratic cost (what 20,000
contacts cost before: about 130 s) shows as a ratio near n_max / n_min / log-factor, far above 1.

    python bench/metrics_scaling.py
    python bench/metrics_scaling.py --sizes 1000,5000,20000,100000 --repeats 5
"""

from __future__ import annotations

import argparse
import math
import statistics
import time

import numpy as np

from grasplens.quality.visual import finger_centroids, visual_quality

SQUARE = np.array([[0.0, 0.0], [1000.0, 0.0], [1000.0, 1000.0], [0.0, 1000.0]])


def _median_time(fn, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def _cases(n: int, rng: np.random.Generator) -> dict:
    spread = rng.uniform(0, 1000, (n, 2))
    clicks = rng.integers(0, 200, (n, 2)).astype(float)
    k = np.arange(n)
    points = np.r_[np.c_[k, np.zeros(n)], np.c_[k, np.full(n, 3.0)]]
    forces = np.r_[np.ones(n), np.full(n, 2.0)]
    fingers = np.r_[k, k]
    return {
        "visual_quality, spread": lambda: visual_quality(spread, [500, 500], SQUARE),
        "visual_quality, clicks": lambda: visual_quality(clicks, [500, 500], SQUARE),
        "finger_centroids": lambda: finger_centroids(points, forces, fingers),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--sizes", default="1000,2000,5000,20000", help="comma-separated n")
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    sizes = sorted(int(s) for s in args.sizes.split(","))
    rng = np.random.default_rng(0)
    print(f"median of {args.repeats} runs; predicted = t(n_min) x (n log n) / (n_min log n_min)")
    print(f"{'case':<26}{'n':>8}{'time':>12}{'predicted':>12}{'ratio':>8}")
    base: dict[str, float] = {}
    for n in sizes:
        for name, fn in _cases(n, rng).items():
            t = _median_time(fn, args.repeats)
            base.setdefault(name, t / (sizes[0] * math.log(sizes[0])))
            predicted = base[name] * n * math.log(n)
            print(f"{name:<26}{n:>8}{t * 1e3:>10.2f}ms{predicted * 1e3:>10.2f}ms"
                  f"{t / predicted:>8.2f}")  # fmt: skip


if __name__ == "__main__":
    main()

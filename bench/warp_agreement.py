"""Agreement of the warp backend with the CPU backend on the same hypotheses.

MuJoCo Warp computes in single precision and solves contacts in parallel, so its trials are
not the CPU's bit for bit; this measures how often they end the same way. For each setup (the
mug with the parallel jaw free-floating and on the table, and with the SDH-2 hand in its first
preshape, free-floating) it simulates the same ``--hypotheses`` with both backends and prints:

- non-colliding: hypotheses that reach the dynamics (collisions are judged on the CPU by both
  backends, identically);
- identical: the share of non-colliding hypotheses with the same outcome (target >= 95 %);
- the success rate of each backend, over non-colliding hypotheses and over all (target: within
  2 points), and the difference in points;
- MCC between the two backends' success labels over the non-colliding hypotheses (1: they
  agree on every trial; "-" when undefined, e.g. no success at all);
- the outcomes on which they differ, most frequent first.

    python bench/warp_agreement.py                      # 2,000 hypotheses, Warp's default device
    python bench/warp_agreement.py --device cpu --hypotheses 300
"""

from __future__ import annotations

import argparse
import tempfile
import time
from collections import Counter
from pathlib import Path

import pandas as pd

from grasplens.analysis.transfer import mcc
from grasplens.database import read
from grasplens.runner import RunConfig, simulate
from grasplens.runner.warp_backend import WarpBackend

SETUPS = (  # (label, object, gripper, context)
    ("mug, parallel jaw, free_float", "mug", "parallel_jaw", "free_float"),
    ("mug, parallel jaw, table:0", "mug", "parallel_jaw", "table:0"),
    ("mug, SDH-2 (first preshape), free_float", "mug", "sdh", "free_float"),
)
COLLISIONS = ("collision", "object_collision")


def outcomes(config: RunConfig, out: Path, backend: WarpBackend | None) -> tuple[pd.Series, float]:
    """Each hypothesis's outcome (indexed by id) and the run's wall time, s."""
    start = time.perf_counter()
    simulate(config, out, execute_tasks=backend)
    elapsed = time.perf_counter() - start
    rows = read(out, columns=["hypothesis_id", "outcome"])
    return rows.set_index("hypothesis_id").outcome.sort_index(), elapsed


def compare(cpu: pd.Series, warp: pd.Series) -> dict:
    """The agreement figures of one setup (see the module docstring)."""
    assert cpu.index.equals(warp.index)
    hit = cpu.isin(COLLISIONS)
    assert (hit == warp.isin(COLLISIONS)).all(), "collisions are judged identically"
    a, b = cpu[~hit] == "success", warp[~hit] == "success"
    tp, fn = int((a & b).sum()), int((~a & b).sum())
    fp, tn = int((a & ~b).sum()), int((~a & ~b).sum())
    differ = Counter(f"{x} -> {y}" for x, y in zip(cpu[~hit], warp[~hit], strict=True) if x != y)
    n = int((~hit).sum())
    return {
        "non_colliding": n,
        "identical": float((cpu[~hit] == warp[~hit]).mean()) if n else float("nan"),
        "cpu_rate": float(a.mean()) if n else float("nan"),
        "warp_rate": float(b.mean()) if n else float("nan"),
        "cpu_rate_all": float((cpu == "success").mean()),
        "warp_rate_all": float((warp == "success").mean()),
        "mcc": mcc(tp, fn, fp, tn),
        "differ": differ.most_common(4),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--hypotheses", type=int, default=2000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--device", default=None)
    parser.add_argument("--nworld", type=int, default=None)
    args = parser.parse_args()

    backend = WarpBackend(nworld=args.nworld, device=args.device)
    print(
        f"{args.hypotheses} hypotheses per setup, seed {args.seed}; CPU backend vs {backend.name}"
    )
    print()
    header = (f"{'setup':<40} {'simulated':>9} {'identical':>9} {'success CPU':>11} "
              f"{'warp':>6} {'diff':>6} {'all: CPU':>8} {'warp':>6} {'MCC':>5}")  # fmt: skip
    print(header)
    print("-" * len(header))
    notes = []
    with tempfile.TemporaryDirectory() as tmp:
        for label, obj, gripper, context in SETUPS:
            config = RunConfig(objects=(obj,), contexts=(context,), gripper=gripper,
                               hypotheses=args.hypotheses, seed=args.seed)  # fmt: skip
            cpu, cpu_time = outcomes(config, Path(tmp) / f"{gripper}-{context}-cpu", None)
            warp, warp_time = outcomes(config, Path(tmp) / f"{gripper}-{context}-warp", backend)
            r = compare(cpu, warp)
            m = "-" if r["mcc"] is None else f"{r['mcc']:.2f}"
            diff = 100 * (r["warp_rate"] - r["cpu_rate"])
            print(f"{label:<40} {r['non_colliding']:>9} {r['identical']:>9.1%} "
                  f"{r['cpu_rate']:>11.1%} {r['warp_rate']:>6.1%} {diff:>+5.1f}p "
                  f"{r['cpu_rate_all']:>8.1%} {r['warp_rate_all']:>6.1%} {m:>5}",
                  flush=True)  # fmt: skip
            differing = ", ".join(f"{k} x{v}" for k, v in r["differ"]) or "none"
            notes.append(f"{label}: differing outcomes (CPU -> warp): {differing}; "
                         f"wall time CPU {cpu_time:.0f} s, warp {warp_time:.0f} s")  # fmt: skip
    print()
    print("\n".join(notes))


if __name__ == "__main__":
    main()

"""IK + manipulability for 10 grasp points x 8 hand orientations (issue 14, part 8).

Points lie on imagined objects on the table in front of the arm (x, y within 0.15 m of the
table's centre, 0.03-0.25 m up), half on a top face (normal +z) and half on a side face (normal
+-x or +-y, the normal pointing away from the object's centre); every point is planned with
``best_configuration`` at m = 8 orientations, from a fresh generator of the same seed, so every
repeat does identical work. Reported: the median over repeats of the wall time for all 10 points
(80 IK problems and their manipulability), per point and per IK problem; how many of the 80
orientations were reachable without touching the table; the median iterations per IK problem;
and the time of one ``manipulability(tcp_jacobian(...))`` alone. One core, no threads.

    python bench/plan_ik.py [--points 10] [--orientations 8] [--repeats 5]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from grasplens.planning import best_configuration, build_arm, manipulability, tcp_jacobian
from grasplens.planning.arm import PANDA_READY


def grasp_points(n: int, seed: int = 0) -> list[tuple[np.ndarray, np.ndarray]]:
    """n (point (3,), outward normal (3,)) pairs, m and unit vectors, world frame."""
    rng = np.random.default_rng(seed)
    sides = np.array([[1.0, 0, 0], [-1.0, 0, 0], [0, 1.0, 0], [0, -1.0, 0]])
    out = []
    for k in range(n):
        point = np.array([*rng.uniform(-0.15, 0.15, 2), rng.uniform(0.03, 0.25)])
        normal = np.array([0.0, 0.0, 1.0]) if k % 2 == 0 else sides[rng.integers(4)]
        out.append((point, normal))
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=int, default=10)
    parser.add_argument("--orientations", type=int, default=8)
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    arm = build_arm()
    points = grasp_points(args.points)
    times, reachable, iterations = [], 0, []
    for _ in range(args.repeats):
        rng = np.random.default_rng(0)
        start = time.perf_counter()
        choices = [best_configuration(arm, p, n, args.orientations, rng) for p, n in points]
        times.append(time.perf_counter() - start)
        reachable = sum(c.reachable for c in choices)
        iterations = [r.total_iterations for c in choices for r in c.results]
        found = sum(c.chosen is not None for c in choices)
    problems = args.points * args.orientations
    total = float(np.median(times))
    start = time.perf_counter()
    for _ in range(1000):
        manipulability(tcp_jacobian(arm, PANDA_READY))
    one = (time.perf_counter() - start) / 1000
    print(f"{args.points} points x {args.orientations} orientations, median of {args.repeats}:")
    print(f"  all points          {total:8.3f} s")
    print(f"  per point           {1000 * total / args.points:8.1f} ms")
    print(f"  per IK problem      {1000 * total / problems:8.2f} ms")
    print(
        f"  reachable           {reachable} / {problems} orientations; {found} / {args.points}"
        " points have a configuration"
    )
    print(f"  iterations per IK   median {np.median(iterations):.0f}, max {max(iterations)}")
    print(f"  manipulability(J)   {1e6 * one:8.1f} us (forward kinematics + mj_jacSite + det)")


if __name__ == "__main__":
    main()

"""Seed 002's planner, time per stage on a 30,000-point cloud and IK for 10 points x 8 orientations.

Part 1, perception and scoring: a simulated depth camera (``simulated_cloud``, 200 x 150
pixels, 1.5 mm depth noise at 1 m, no dropout, so every pixel is a point: 30,000 points) looks
at a built-in object on the table from the default viewpoint (most points are table) and from
half as far (the object has several times more points); ``plan_grasp`` runs on it and the
seconds of each stage (table plane, object cluster, box, normals, regions, candidates) are
recorded; the median over repeats of each stage and of their sum is printed next to the
paper's "real time" target of 0.2 s on one core, as a ratio.

Part 2, orientation and arm (what bench/plan_ik.py measured): 10 grasp points on imagined
objects in front of the arm (x, y within 0.15 m of the table's centre, 0.03-0.25 m up; half on
a top face, normal +z, half on a side face, normal +-x or +-y), each planned by
``best_configuration`` at m = 8 orientations from a fresh generator of the same seed, so every
repeat does identical work: the median wall time for all 80 IK problems and their
manipulability, per point and per problem, how many were reachable without touching the table,
the iterations per problem, and one ``manipulability(tcp_jacobian(...))`` alone. Also the IK
stage of the plan of part 1 (its 10 best candidates x 8 orientations).

One core: the BLAS thread pools are limited to 1 thread before numpy loads.

    python bench/plan_latency.py [--object box:0.06x0.08x0.1] [--repeats 20] [--ik-repeats 5]
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")
os.environ.setdefault("MUJOCO_GL", "egl")

import argparse  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

from grasplens.planning import (  # noqa: E402
    best_configuration,
    build_arm,
    manipulability,
    plan_grasp,
    simulated_cloud,
    tcp_jacobian,
)
from grasplens.planning.arm import PANDA_READY  # noqa: E402
from grasplens.planning.pipeline import DEFAULT_EYE, DEFAULT_TARGET  # noqa: E402
from grasplens.sim.camera import CameraIntrinsics, DepthNoise, look_at  # noqa: E402

TARGET_S = 0.2  # the paper's "real time" for perception and scoring, one core
PERCEPTION_STAGES = ("table", "cluster", "box", "normals", "regions", "candidates")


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


def perception(args: argparse.Namespace, arm, closer: float) -> None:
    camera = CameraIntrinsics.from_fovy(200, 150, 45.0)
    eye, target = np.array(DEFAULT_EYE), np.array(DEFAULT_TARGET)
    view = look_at(target + closer * (eye - target), target)
    sim = simulated_cloud(
        args.object, view=view, intrinsics=camera, noise=DepthNoise(sigma_at_1m=0.0015), seed=0
    )
    cloud = sim.points
    stages: dict[str, list[float]] = {s: [] for s in PERCEPTION_STAGES}
    totals = []
    plan = None
    for _ in range(args.repeats):
        # n = 10, m = 8, but the IK is timed apart (part 2), so it runs once, on the first plan.
        plan = plan_grasp(cloud, args.task, viewpoint=sim.viewpoint, arm=arm, n=10,
                          m=8 if plan is None else 1)  # fmt: skip
        for s in PERCEPTION_STAGES:
            stages[s].append(plan.timings[s])
        totals.append(plan.perception_seconds)
    assert plan is not None
    total = float(np.median(totals))
    print(f"perception + scoring, camera at {closer:.2f} x the default distance, "
          f"{cloud.shape[0]} points ({plan.object_points.shape[0]} on "
          f"the object {args.object}), task {args.task}, median of {args.repeats}:")  # fmt: skip
    for s in PERCEPTION_STAGES:
        print(f"  {s:<20}{1000 * float(np.median(stages[s])):8.2f} ms")
    print(
        f"  {'total':<20}{1000 * total:8.2f} ms   target {1000 * TARGET_S:.0f} ms: "
        f"{total / TARGET_S:.2f} x the target ({'met' if total < TARGET_S else 'missed'})"
    )
    print(f"  box {' x '.join(f'{s:.3f}' for s in plan.box.size)} m, "
          f"{len(plan.regions)} regions, {len(plan.candidates or [])} candidates")  # fmt: skip


def inverse_kinematics(args: argparse.Namespace, arm) -> None:
    points = grasp_points(args.points)
    times, reachable, found, iterations = [], 0, 0, []
    for _ in range(args.ik_repeats):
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
    print(f"IK + manipulability, {args.points} points x {args.orientations} orientations, "
          f"median of {args.ik_repeats}:")  # fmt: skip
    print(f"  all points          {total:8.3f} s")
    print(f"  per point           {1000 * total / args.points:8.1f} ms")
    print(f"  per IK problem      {1000 * total / problems:8.2f} ms")
    print(f"  reachable           {reachable} / {problems} orientations; {found} / "
          f"{args.points} points have a configuration")  # fmt: skip
    print(f"  iterations per IK   median {np.median(iterations):.0f}, max {max(iterations)}")
    print(f"  manipulability(J)   {1e6 * one:8.1f} us (forward kinematics + mj_jacSite + det)")
    sim = simulated_cloud(args.object, seed=0)
    ik = []
    for _ in range(args.ik_repeats):
        plan = plan_grasp(sim.points, args.task, viewpoint=sim.viewpoint, arm=arm, n=10, m=8)
        ik.append(plan.timings["ik"])
    reached = sum(c.reachable for c in plan.choices)
    count = len(plan.candidates or [])
    print(f"  the plan's IK stage {float(np.median(ik)):8.3f} s for its {count} candidates x 8 "
          f"orientations ({reached} reachable)")  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--object", default="box:0.06x0.08x0.1")
    parser.add_argument("--task", default="handover", choices=["handover", "explore"])
    parser.add_argument("--repeats", type=int, default=20)
    parser.add_argument("--points", type=int, default=10)
    parser.add_argument("--orientations", type=int, default=8)
    parser.add_argument("--ik-repeats", type=int, default=5)
    args = parser.parse_args()
    arm = build_arm()
    perception(args, arm, 1.0)  # the object is a small part of the view, as in the tests
    perception(args, arm, 0.5)  # the object fills much of it: more points to analyse
    inverse_kinematics(args, arm)


if __name__ == "__main__":
    main()

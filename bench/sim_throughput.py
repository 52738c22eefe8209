"""Simulation throughput: non-colliding trials/s against MuJoCo's own ceiling on the same scene.

For the built-in mug in ``table:0`` with the parallel jaw, it runs the full pipeline (sampling,
collision filter, trials, Parquet writes) with 1 and 2 workers and reports:

- non-colliding trials/s end to end (wall time of the whole run, start-up included),
- steps per non-colliding trial (mean),
- the ceiling: raw ``mj_step`` steps/s of the same compiled scene with the gripper closed on the
  object, divided by the steps per trial,
- the ratios: trials/s per worker ÷ ceiling, and 2 workers ÷ 1 worker.

Each figure is the median of ``--repeats`` runs (the machine is shared and noisy).

    python bench/sim_throughput.py [--hypotheses 20000] [--repeats 3]
    python bench/sim_throughput.py --scale 100000     # the paper's scale, on demand
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

import mujoco

from grasplens.database import read
from grasplens.geometry import SE3
from grasplens.runner import RunConfig, default_workers, simulate
from grasplens.runner.config import load_run_objects
from grasplens.sim import build_scene, run_trial

COLLIDING = ("collision", "object_collision")


def pipeline_rate(config: RunConfig, workers: int) -> tuple[float, float, int, object]:
    """(non-colliding trials/s end to end, mean steps per non-colliding trial, n, frame)."""
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "db"
        start = time.perf_counter()
        simulate(config, out, workers=workers)
        wall = time.perf_counter() - start
        df = read(out)
    simulated = df[~df.outcome.isin(COLLIDING)]
    return len(simulated) / wall, float(simulated.steps.mean()), len(simulated), df


def raw_step_rate(config: RunConfig, df, steps: int = 2000, grasps: int = 10) -> float:
    """Raw mj_step steps/s of the scene with the gripper closed on the object.

    The median over up to ``grasps`` successful hypotheses (how many contacts a grasp has
    changes the cost of a step), each timed once over ``steps`` steps in one C loop.
    """
    obj = load_run_objects(config)[0]
    scene = build_scene(obj, config.make_gripper(), config.context(config.contexts[0]), config.sim)
    held = df[df.outcome == "success"].head(grasps)
    if held.empty:
        raise SystemExit("no successful trial to hold the object; raise --hypotheses")
    m, d = scene.model, scene.data
    rates = []
    for row in held.itertuples():
        pose = SE3(
            (row.pos_x, row.pos_y, row.pos_z), (row.quat_w, row.quat_x, row.quat_y, row.quat_z)
        )
        run_trial(scene, pose, row.preshape)  # leaves the object held in the closed gripper
        start = time.perf_counter()
        mujoco.mj_step(m, d, steps)
        rates.append(steps / (time.perf_counter() - start))
    return statistics.median(rates)


def scale(config: RunConfig, workers: int) -> None:
    """One long run: wall time, trials/s, peak memory per worker, database size on disk."""
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "db"
        stats = simulate(config, out, workers=workers)
        files = list((out / "trials").rglob("*.parquet"))
        size = sum(f.stat().st_size for f in files)
        df = read(out, columns=["outcome"])
    simulated = int((~df.outcome.isin(COLLIDING)).sum())
    print(f"scale: {config.hypotheses} hypotheses x {config.contexts[0]}, {workers} workers")
    print(f"wall time                             {stats.wall_time:10.1f} s")
    print(f"all trials/s                          {stats.done / stats.wall_time:10.1f}")
    print(f"non-colliding trials/s                {simulated / stats.wall_time:10.1f}"
          f"  ({simulated} non-colliding)")  # fmt: skip
    print(f"peak memory per worker                {stats.peak_worker_rss / 2**20:10.0f} MiB")
    print(f"database on disk                      {size / 2**20:10.1f} MiB in {len(files)} files")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--object", default="mug")
    parser.add_argument("--context", default="table:0")
    parser.add_argument("--hypotheses", type=int, default=20000)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument(
        "--scale",
        type=int,
        metavar="N",
        help="instead: one run of N hypotheses (e.g. 100000) on all cores; wall time, memory, size",
    )
    args = parser.parse_args()
    if args.scale:
        config = RunConfig(objects=(args.object,), contexts=(args.context,), hypotheses=args.scale)
        scale(config, default_workers())
        return
    config = RunConfig(objects=(args.object,), contexts=(args.context,), hypotheses=args.hypotheses)

    results = {}
    for workers in (1, 2):
        runs = [pipeline_rate(config, workers) for _ in range(args.repeats)]
        results[workers] = (
            statistics.median(r[0] for r in runs),
            statistics.median(r[1] for r in runs),
            runs[0][2],
        )
    df = runs[0][3]
    steps_per_trial = results[1][1]
    raw = raw_step_rate(config, df)
    ceiling = raw / steps_per_trial

    one, two = results[1][0], results[2][0]
    print(f"scene: {args.object} / parallel_jaw / {args.context}, {args.hypotheses} hypotheses, "
          f"{results[1][2]} non-colliding, median of {args.repeats}")  # fmt: skip
    print(f"steps per non-colliding trial        {steps_per_trial:10.1f}")
    print(f"raw mj_step, gripper closed on object {raw:10.0f} steps/s")
    print(f"ceiling (raw / steps per trial)       {ceiling:10.1f} trials/s per core")
    print(f"1 worker                              {one:10.1f} non-colliding trials/s")
    print(f"2 workers                             {two:10.1f} non-colliding trials/s")
    print(f"ratio 1 worker / ceiling              {one / ceiling:10.2f}")
    print(f"ratio 2 workers / 2 x ceiling         {two / (2 * ceiling):10.2f}")
    print(f"ratio 2 workers / 1 worker            {two / one:10.2f}")


if __name__ == "__main__":
    main()

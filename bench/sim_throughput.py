"""Simulation throughput: non-colliding trials/s against MuJoCo's own ceilings on the same scene.

For the built-in mug in ``table:0`` with the parallel jaw, it runs the full pipeline (sampling,
collision filter, trials, Parquet writes) with 1 and 2 workers and reports:

- non-colliding trials/s end to end (wall time of the whole run, start-up included), and that
  wall time,
- steps per non-colliding trial (mean),
- two ceilings, each a raw MuJoCo steps/s divided by the steps per trial:

  - held grasp: ``mj_step`` of the compiled scene with the gripper closed on the object and
    holding it still. That is MuJoCo's cheapest state of a grasp (static contacts, warm-started
    solver), while trials also step through closing transients and lifts, so this is an upper
    bound that even code with no overhead at all would not reach on a typical run.
  - replay: the run's own non-colliding trials (all, or ``--replay-trials`` of them), each run
    once through ``run_trial`` while its ``mj_step`` calls are recorded (the state before the
    first step, then the controls and step count of each call), then replayed with nothing
    between the steps: one ``mujoco.rollout`` call per trial, checked to end in the very same
    ``qpos``. This is exactly the physics of the same trials, and the figure the target "0.8 of
    the ceiling" is judged against; a ratio to it measures only the overhead outside the
    physics (trial logic, collision filter, sampling, writing, start-up).

- the ratios: trials/s per worker ÷ each ceiling, and 2 workers ÷ 1 worker, also as a share of
  the hardware's own scaling (two processes replaying at once ÷ one), which on a shared or
  hyper-threaded machine is itself below 2.

The 1-worker ratio to the replay ceiling is also measured a second way, much less sensitive to
a shared machine whose speed changes from one second to the next: the share of the 1-worker
run's own wall time spent inside ``mj_step`` (timed call by call during that run), times how
fast MuJoCo steps inside trials relative to the replay (each trial re-run and replayed right
after it, milliseconds apart). The product is the same ratio, replay time over run time, with
each factor taken from times measured together.

A first 1-worker run (the cold start of a fresh process) provides the trials to replay and is
reported on its own. Then each of ``--repeats`` rounds runs replay, 1 worker, replay, 2 workers,
replay, held grasp, two replays at once, the paired trials and replays, and takes each ratio
within itself, against the mean of the replays just before and after that run (the machine is
shared and its speed drifts). Reported: the median over rounds of each figure and each ratio.

    python bench/sim_throughput.py [--hypotheses 20000] [--repeats 5] [--replay-trials N]
    python bench/sim_throughput.py --scale 100000     # the paper's scale, on demand
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import statistics
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import mujoco
import mujoco.rollout
import numpy as np

from grasplens.database import read
from grasplens.geometry import SE3
from grasplens.runner import RunConfig, default_workers, simulate
from grasplens.runner.config import load_run_objects
from grasplens.sim import build_scene, run_trial

COLLIDING = ("collision", "object_collision")
_INTEGRATION = mujoco.mjtState.mjSTATE_INTEGRATION
_FULLPHYSICS = mujoco.mjtState.mjSTATE_FULLPHYSICS
_CTRL = int(mujoco.mjtState.mjSTATE_CTRL)
_LABEL = 46  # width of the label column of the report


class _StepTimer:
    """Stands in for ``mujoco.mj_step`` and adds up the seconds spent inside it."""

    def __init__(self, step):
        self._step = step
        self.seconds = 0.0

    def __call__(self, m, d, nstep: int = 1) -> None:
        start = time.perf_counter()
        self._step(m, d, nstep)
        self.seconds += time.perf_counter() - start


def pipeline_rate(config: RunConfig, workers: int, time_steps: bool = False) -> tuple:
    """(non-colliding trials/s end to end, mean steps per non-colliding trial, n, wall s, frame,
    share of the wall time inside ``mj_step``).

    time_steps : time every ``mj_step`` call of the run (1 worker: they run in this process;
        the timing adds about 0.3 µs to each call, 0.1% of the run). The share is NaN without.
    """
    original, timer = mujoco.mj_step, _StepTimer(mujoco.mj_step)
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "db"
        if time_steps:
            mujoco.mj_step = timer
        try:
            start = time.perf_counter()
            simulate(config, out, workers=workers)
            wall = time.perf_counter() - start
        finally:
            mujoco.mj_step = original
        df = read(out)
    simulated = df[~df.outcome.isin(COLLIDING)]
    share = timer.seconds / wall if time_steps else float("nan")
    return len(simulated) / wall, float(simulated.steps.mean()), len(simulated), wall, df, share


def _scene(config: RunConfig):
    obj = load_run_objects(config)[0]
    return build_scene(obj, config.make_gripper(), config.context(config.contexts[0]), config.sim)


def _pose(row) -> SE3:
    return SE3((row.pos_x, row.pos_y, row.pos_z), (row.quat_w, row.quat_x, row.quat_y, row.quat_z))


def raw_step_rate(scene, df, steps: int = 2000, grasps: int = 10) -> float:
    """Raw mj_step steps/s of the scene with the gripper closed on the object.

    The median over up to ``grasps`` successful hypotheses (how many contacts a grasp has
    changes the cost of a step), each timed once over ``steps`` steps in one C loop.
    """
    held = df[df.outcome == "success"].head(grasps)
    if held.empty:
        raise SystemExit("no successful trial to hold the object; raise --hypotheses")
    m, d = scene.model, scene.data
    rates = []
    for row in held.itertuples():
        run_trial(scene, _pose(row), row.preshape)  # leaves the object held in the closed gripper
        start = time.perf_counter()
        mujoco.mj_step(m, d, steps)
        rates.append(steps / (time.perf_counter() - start))
    return statistics.median(rates)


@dataclass
class _Recording:
    """What one trial handed to MuJoCo, enough to step it again with no trial logic.

    body_pos, body_quat: the TCP body's pose, which a trial sets in the model. state: the
    mjSTATE_INTEGRATION state just before the first step. control: (steps, nu), the ctrl of every
    single step. qpos: where the trial ended.
    """

    body_pos: np.ndarray
    body_quat: np.ndarray
    state: np.ndarray
    control: np.ndarray
    qpos: np.ndarray


class _StepRecorder:
    """Stands in for ``mujoco.mj_step`` during a trial: notes the state before the first step and
    each call's ctrl and step count, then steps as usual."""

    def __init__(self, step):
        self._step = step
        self.reset()

    def reset(self) -> None:
        self.state: np.ndarray | None = None
        self.calls: list[tuple[np.ndarray, int]] = []

    def __call__(self, m, d, nstep: int = 1) -> None:
        if self.state is None:
            self.state = np.empty(mujoco.mj_stateSize(m, _INTEGRATION))
            mujoco.mj_getState(m, d, self.state, _INTEGRATION)
        self.calls.append((d.ctrl.copy(), int(nstep)))
        self._step(m, d, nstep)


def _sample(df, n: int):
    """Up to ``n`` non-colliding trials (all for n = 0), evenly spaced by hypothesis id."""
    simulated = df[~df.outcome.isin(COLLIDING)].sort_values(
        ["hypothesis_id", "preshape"], kind="stable"
    )
    if simulated.empty:
        raise SystemExit("no non-colliding trial to replay; raise --hypotheses")
    n = len(simulated) if n == 0 else min(n, len(simulated))
    rows = np.unique(np.linspace(0, len(simulated) - 1, n).round())
    return simulated.iloc[rows.astype(int)]


def record_trials(scene, sample) -> list[_Recording]:
    """Run each sampled trial once through ``run_trial`` with ``mujoco.mj_step`` recorded."""
    m, d, tcp = scene.model, scene.data, scene.tcp_body
    original = mujoco.mj_step
    recorder = _StepRecorder(original)
    recordings, differ = [], 0
    mujoco.mj_step = recorder
    try:
        for row in sample.itertuples():
            recorder.reset()
            result = run_trial(scene, _pose(row), row.preshape)
            differ += result.outcome != row.outcome or (
                result.outcome != "sim_failure" and result.steps != row.steps
            )
            if not recorder.calls:
                continue
            control = np.concatenate([np.tile(c, (n, 1)) for c, n in recorder.calls])
            recordings.append(
                _Recording(
                    m.body_pos[tcp].copy(),
                    m.body_quat[tcp].copy(),
                    recorder.state,
                    control,
                    d.qpos.copy(),
                )
            )
    finally:
        mujoco.mj_step = original
    if differ:
        print(f"warning: {differ} of {len(sample)} re-run trials differ from the database rows")
    return recordings


def _replay_jobs(scene, recordings: list[_Recording]) -> list[tuple]:
    """Everything ``rollout`` needs for each recorded trial, prepared before any timing."""
    m, d = scene.model, scene.data
    nstate = mujoco.mj_stateSize(m, _FULLPHYSICS)
    jobs = []
    for rec in recordings:
        mujoco.mj_setState(m, d, rec.state, _INTEGRATION)
        full = np.empty((1, nstate))
        mujoco.mj_getState(m, d, full[0], _FULLPHYSICS)
        steps = len(rec.control)
        out = (np.empty((1, steps, nstate)), np.empty((1, steps, m.nsensordata)))
        jobs.append((rec, full, d.qacc_warmstart[None].copy(), rec.control[None].copy(), out))
    return jobs


def _replay(roller, scene, job) -> None:
    """Step one recorded trial again, all of its steps in one ``rollout`` call."""
    m, d, tcp = scene.model, scene.data, scene.tcp_body
    rec, full, warm, control, (state, sensors) = job
    m.body_pos[tcp] = rec.body_pos
    m.body_quat[tcp] = rec.body_quat
    mujoco.mj_setState(m, d, rec.state, _INTEGRATION)
    roller.rollout(
        [m], [d], full, control, control_spec=_CTRL, skip_checks=True, nstep=len(control[0]),
        initial_warmstart=warm, state=state, sensordata=sensors,
    )  # fmt: skip


def replay_step_rate(
    scene, recordings: list[_Recording], repeats: int, warm_up: bool = True
) -> float:
    """Raw steps/s of replaying the recorded trials, one ``rollout`` call each; median of repeats.

    Every replay is checked (outside the timing) to end in the qpos its trial reached.
    """
    jobs = _replay_jobs(scene, recordings)
    total = sum(len(rec.control) for rec in recordings)
    times = []
    with mujoco.rollout.Rollout(nthread=0) as roller:
        for _ in range(int(warm_up) + repeats):  # a warm-up pass is not timed
            start = time.perf_counter()
            for job in jobs:
                _replay(roller, scene, job)
            times.append(time.perf_counter() - start)
            _check_replay(scene, jobs)
    return total / statistics.median(times[int(warm_up) :])


def trial_step_speed(scene, sample, recordings: list[_Recording]) -> float:
    """How fast MuJoCo steps inside trials relative to the replay of the same steps.

    Each trial is run through ``run_trial`` (its ``mj_step`` calls timed) and replayed right
    after, so the two times of a pair are milliseconds apart; returns the replay's total time
    over the trials' (below 1 when the Python between the calls slows MuJoCo down, through
    the caches it evicts).
    """
    jobs = _replay_jobs(scene, recordings)
    rows = list(sample.itertuples())
    original = mujoco.mj_step
    in_trials = replayed = 0.0
    with mujoco.rollout.Rollout(nthread=0) as roller:
        for row, job in zip(rows, jobs, strict=True):
            timer = mujoco.mj_step = _StepTimer(original)
            try:
                run_trial(scene, _pose(row), row.preshape)
            finally:
                mujoco.mj_step = original
            start = time.perf_counter()
            _replay(roller, scene, job)
            replayed += time.perf_counter() - start
            in_trials += timer.seconds
    _check_replay(scene, jobs)
    return replayed / in_trials


def _replay_in_child(scene, recordings, barrier, results) -> None:
    """Warm up, wait for the other processes, then time one replay pass and report it."""
    replay_step_rate(scene, recordings, 1, warm_up=False)  # the warm-up pass, not used
    barrier.wait()
    results.put(replay_step_rate(scene, recordings, 1, warm_up=False))


def parallel_replay_rate(scene, recordings: list[_Recording], processes: int = 2) -> float:
    """Total raw steps/s of ``processes`` forked processes replaying the trials at once.

    The hardware's own scaling for this physics: two busy cores share caches, memory bandwidth
    and often a lower clock, so even pure MuJoCo does not run twice as fast on two.
    """
    ctx = mp.get_context("fork")
    barrier, results = ctx.Barrier(processes), ctx.Queue()
    children = [
        ctx.Process(target=_replay_in_child, args=(scene, recordings, barrier, results))
        for _ in range(processes)
    ]
    for child in children:
        child.start()
    rates = [results.get() for _ in children]
    for child in children:
        child.join()
    return sum(rates)


def _check_replay(scene, jobs) -> None:
    nq = scene.model.nq
    qpos_at = mujoco.mj_stateSize(scene.model, mujoco.mjtState.mjSTATE_TIME)  # qpos follows time
    wrong = [
        float(np.abs(state[0, -1, qpos_at : qpos_at + nq] - rec.qpos).max())
        for rec, _, _, _, (state, _) in jobs
        if not np.allclose(state[0, -1, qpos_at : qpos_at + nq], rec.qpos, rtol=0, atol=1e-12)
    ]
    if wrong:
        raise SystemExit(
            f"replay does not reproduce the trials: {len(wrong)} of {len(jobs)} end elsewhere "
            f"(max |qpos difference| {max(wrong):.3g}); the replay ceiling would be meaningless"
        )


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


def _line(label: str, value: str, unit: str = "") -> None:
    print(f"{label:<{_LABEL}}{value:>10}{unit}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--object", default="mug")
    parser.add_argument("--context", default="table:0")
    parser.add_argument("--hypotheses", type=int, default=20000)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument(
        "--replay-trials",
        type=int,
        default=0,
        metavar="N",
        help="replay only N of the run's non-colliding trials (default 0: all of them)",
    )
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
    if args.repeats < 1 or args.replay_trials < 0:
        parser.error("--repeats must be at least 1 and --replay-trials at least 0")
    config = RunConfig(objects=(args.object,), contexts=(args.context,), hypotheses=args.hypotheses)

    # A first run (a fresh process's cold start: lazy imports, caches) gives the trials to
    # replay; its wall time is reported on its own. Then rounds: each brackets a pipeline run
    # with replays (replay, 1 worker, replay, 2 workers, replay, held grasp, two replays at
    # once, paired trial/replay) and takes every ratio within itself against the mean of the
    # replays just before and after, because the machine's speed drifts. Reported: the median
    # over rounds of each figure and each ratio.
    first = pipeline_rate(config, 1)
    df, steps_per_trial = first[4], first[1]
    scene = _scene(config)
    sample = _sample(df, args.replay_trials)
    recordings = record_trials(scene, sample)
    rounds = []
    for _ in range(args.repeats):
        before = replay_step_rate(scene, recordings, 1, warm_up=not rounds)
        one = pipeline_rate(config, 1, time_steps=True)
        between = replay_step_rate(scene, recordings, 1, warm_up=False)
        two = pipeline_rate(config, 2)
        after = replay_step_rate(scene, recordings, 1, warm_up=False)
        held = raw_step_rate(scene, df)  # the replays' scene: compiled once
        parallel = parallel_replay_rate(scene, recordings)
        speed = trial_step_speed(scene, sample, recordings)
        replay_one, replay_two = (before + between) / 2, (between + after) / 2
        rounds.append(
            {
                "n": one[2],
                "steps": steps_per_trial,
                "held": held,
                "ceiling": held / steps_per_trial,
                "replay": (before + between + after) / 3,
                "replay_ceiling": (before + between + after) / 3 / steps_per_trial,
                "one": one[0],
                "two": two[0],
                "wall_one": one[3],
                "wall_two": two[3],
                "parallel/replay": parallel / after,
                "one/replay": one[0] / (replay_one / steps_per_trial),
                "two/replay": two[0] / (2 * replay_two / steps_per_trial),
                "share": one[5],
                "speed": speed,
                "robust": one[5] * speed,
            }
        )
    for r in rounds:
        r["one/ceiling"] = r["one"] / r["ceiling"]
        r["two/ceiling"] = r["two"] / (2 * r["ceiling"])
        r["two/one"] = r["two"] / r["one"]
        r["two/one/hardware"] = r["two/one"] / r["parallel/replay"]

    def med(key: str) -> float:
        return statistics.median(r[key] for r in rounds)

    def each(key: str) -> str:
        return "  (rounds: " + " ".join(f"{r[key]:.2f}" for r in rounds) + ")"

    print(f"scene: {args.object} / parallel_jaw / {args.context}, {args.hypotheses} hypotheses, "
          f"{rounds[0]['n']} non-colliding, median of {args.repeats} rounds")  # fmt: skip
    _line("hypotheses per run", f"{args.hypotheses}")
    _line("first run, 1 worker, cold process", f"{first[3]:.2f}", " s")
    _line("steps per non-colliding trial", f"{med('steps'):.1f}")
    _line("raw mj_step, gripper closed on object", f"{med('held'):.0f}", " steps/s")
    _line("ceiling (raw / steps per trial)", f"{med('ceiling'):.1f}", " trials/s per core")
    _line(
        "raw mj_step, replaying the trials' own steps",
        f"{med('replay'):.0f}",
        f" steps/s  ({len(recordings)} trials)",
    )
    _line("ceiling from replay", f"{med('replay_ceiling'):.1f}", " trials/s per core")
    _line("1 worker", f"{med('one'):.1f}", " non-colliding trials/s")
    _line("2 workers", f"{med('two'):.1f}", " non-colliding trials/s")
    _line("wall time, 1 worker", f"{med('wall_one'):.2f}", " s")
    _line("wall time, 2 workers", f"{med('wall_two'):.2f}", " s")
    _line("ratio 1 worker / ceiling", f"{med('one/ceiling'):.2f}", each("one/ceiling"))
    _line("ratio 2 workers / 2 x ceiling", f"{med('two/ceiling'):.2f}", each("two/ceiling"))
    _line("ratio 1 worker / replay ceiling", f"{med('one/replay'):.2f}", each("one/replay"))
    _line("1 worker: share of its wall time in mj_step", f"{med('share'):.2f}", each("share"))
    _line("mj_step in trials / in replay, paired", f"{med('speed'):.2f}", each("speed"))
    _line("ratio 1 worker / replay ceiling, paired", f"{med('robust'):.2f}", each("robust"))
    _line("ratio 2 workers / 2 x replay ceiling", f"{med('two/replay'):.2f}", each("two/replay"))
    _line("ratio 2 workers / 1 worker", f"{med('two/one'):.2f}", each("two/one"))
    _line(
        "raw replay, 2 processes at once / 1 process",
        f"{med('parallel/replay'):.2f}",
        each("parallel/replay"),
    )
    _line(
        "2 workers / 1 worker, share of that scaling",
        f"{med('two/one/hardware'):.2f}",
        each("two/one/hardware"),
    )


if __name__ == "__main__":
    main()

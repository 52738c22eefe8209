"""Running a whole simulation: plan the batches still missing, execute them, write as they finish.

The local backend runs batches in worker processes that write their own rows
(:mod:`grasplens.runner.pool`), or in this process for one worker; with Ray, this process writes
what the tasks return. Results do not depend on the number of workers: each hypothesis is drawn
from (seed, id) and each trial starts from a reset state. Finished batches are buffered briefly
and written atomically, so a run killed at any moment keeps every batch written before and
resumes where it stopped.
"""

from __future__ import annotations

import os
import sys
import threading
import time
import warnings
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass
from itertools import chain, islice
from pathlib import Path
from typing import TypeAlias

import numpy as np
import pyarrow as pa

from grasplens.errors import ConfigError, GraspLensWarning
from grasplens.runner.config import RunConfig
from grasplens.runner.plan import RunPlan, check_inputs
from grasplens.runner.pool import BatchDone, RowBuffer, WritingPool, outcome_counts, peak_rss
from grasplens.runner.worker import execute, prepare
from grasplens.sim.batch import BatchTask

__all__ = [
    "BACKENDS",
    "START_METHODS",
    "RunStats",
    "capped_workers",
    "default_workers",
    "plan_batches",
    "simulate",
    "start_method",
]

# Hypotheses per task: tasks shrink as the run nears its end (guided scheduling: each takes
# 1/GUIDED of what is left per worker), so the workers finish together; never so few that
# per-task overhead shows, never so many that a kill loses much. Batching never changes a result.
MIN_BATCH, MAX_BATCH, GUIDED = 64, 1024, 2
FLUSH_ROWS = 8192  # rows a writer (this process, or each pool worker) buffers before a write...
FLUSH_SECONDS = 5.0  # ...or seconds since the last write, whichever comes first
START_METHODS = ("fork", "spawn", "forkserver")  # how worker processes may start


def default_workers() -> int:
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1


@dataclass
class RunStats:
    """What a run did: trials planned (missing before the run), done now, skipped as stored.

    peak_worker_rss : the largest resident memory a worker process reached (bytes); with one
        worker the main process itself. Workers keep a few compiled scenes and one batch, so it
        does not grow with the number of hypotheses.
    """

    planned: int
    done: int
    skipped: int
    wall_time: float
    outcomes: dict
    peak_worker_rss: int = 0


def plan_batches(plan: RunPlan, stored: dict, workers: int = 1) -> tuple[int, Iterator[BatchTask]]:
    """The hypothesis ids not yet stored, for every object, context and preshape, as batches.

    stored : {(object, gripper, preshape, context): set of ids} already in the database.

    Returns the number of trials to run and the batches, made lazily: memory does not grow with
    the number of hypotheses.
    """
    keys = [
        (index, name, context.name, preshape)
        for index, name in enumerate(plan.object_names)
        for context in plan.contexts
        for preshape in plan.preshapes
    ]
    done = {k: stored.get((k[1], plan.gripper.name, k[3], k[2])) for k in keys}
    total = sum(plan.count_missing(done[k]) for k in keys)

    def batches() -> Iterator[BatchTask]:
        remaining = total
        for key in keys:
            index, _name, context, preshape = key
            pending = np.empty(0, dtype=np.int64)
            blocks = plan.missing_ids(done[key])
            while True:
                share = -(-remaining // (GUIDED * workers)) if workers > 1 else MAX_BATCH
                size = int(np.clip(share, MIN_BATCH, MAX_BATCH))
                while len(pending) < size:
                    block = next(blocks, None)
                    if block is None:
                        break
                    pending = np.concatenate([pending, block])
                if not len(pending):
                    break
                chunk, pending = pending[:size], pending[size:]
                remaining -= len(chunk)
                yield BatchTask(index, context, preshape, tuple(chunk.tolist()))

    return total, batches()


def start_method() -> str:
    """How worker processes start: ``GRASPLENS_START_METHOD`` if set, else fork where safe.

    A forked worker starts in milliseconds with this process's imports, objects and compiled
    scenes; a spawned one pays about 1 s of imports and its own scene compilation. Fork is used
    on Linux when this process runs no other Python thread (a thread holding a lock at the fork
    would leave that lock held in the child). NumPy's and Arrow's native thread pools reinstall
    themselves after a fork. Everywhere else, and when other Python threads run (a Jupyter kernel,
    say), workers are spawned.
    """
    chosen = os.environ.get("GRASPLENS_START_METHOD")
    if chosen:
        if chosen not in START_METHODS:
            raise ConfigError(
                f"GRASPLENS_START_METHOD={chosen!r}; expected one of {', '.join(START_METHODS)}"
            )
        return chosen
    if sys.platform.startswith("linux") and threading.active_count() == 1:
        return "fork"
    return "spawn"


def _run_tasks(plan: RunPlan, tasks: Iterable[BatchTask], workers: int) -> Iterator[pa.Table]:
    """The local backend in this process; :func:`simulate` runs a :func:`_pool` instead when
    there are several workers and tasks."""
    for task in tasks:
        yield execute(plan, task)


def _pool(
    plan: RunPlan,
    scenes: Iterable[tuple[int, str]],
    workers: int,
    out: Path,
    flush_rows: int,
    flush_seconds: float,
) -> WritingPool:
    """The local pool for a run, its ``scenes`` (object index, context) compiled here first if
    the workers fork."""
    method = start_method()
    if method == "fork":  # the forked workers inherit the compiled scenes
        for index, context in scenes:
            prepare(plan, index, context)
    return WritingPool(plan, out, workers, method, flush_rows, flush_seconds)


#: What runs a run's tasks: (plan, tasks, workers) -> each task's rows, in any order.
Backend: TypeAlias = Callable[[RunPlan, Iterable[BatchTask], int], Iterable[pa.Table]]


def _ray_backend(address: str | None) -> Backend:
    from grasplens.runner.ray_backend import RayBackend

    return RayBackend(address)


def _local_backend(address: str | None) -> Backend:
    if address is not None:
        raise ConfigError(f"--address {address!r} needs --backend ray; the local backend has none")
    return _run_tasks


def _warp_backend(address: str | None) -> Backend:
    from grasplens.runner.warp_backend import WarpBackend

    if address is not None:
        raise ConfigError(f"--address {address!r} needs --backend ray; the warp backend has none")
    return WarpBackend()


BACKENDS: dict[str, Callable[[str | None], Backend]] = {
    "local": _local_backend,
    "ray": _ray_backend,
    "warp": _warp_backend,
}


def simulate(
    config: RunConfig,
    out: str | Path,
    *,
    workers: int | None = None,
    backend: str = "local",
    address: str | None = None,
    progress: Callable[[int, int], None] | None = None,
    execute_tasks: Backend | None = None,
    flush_rows: int = FLUSH_ROWS,
    flush_seconds: float = FLUSH_SECONDS,
) -> RunStats:
    """Run (or resume) the simulation of ``config`` into the database folder ``out``.

    workers : processes (local) or CPUs of a local Ray instance; default: the cores here.
    backend : "local" (process pool), "ray" (tasks on the Ray cluster at ``address``, or on
        a local Ray instance when ``address`` is None) or "warp" (MuJoCo Warp on a GPU, or
        on Warp's CPU device; :class:`grasplens.runner.warp_backend.WarpBackend`). Results
        are the same with local and ray; warp's agree in most trials, not bit for bit, so a
        database is resumed only with the engine that began it (CPU MuJoCo or MuJoCo Warp).
    progress : called as progress(done, total) after each finished batch.
    execute_tasks : a backend object to use instead of ``backend`` (same call signature).
    flush_rows, flush_seconds : finished rows are written once this many are buffered or this
        long after the last write (by each worker of the local pool, which writes its own); a
        kill loses at most those (they are rerun on resume). A run stopped by Ctrl-C or an error
        writes what it finished before it stops (the local pool's workers first finish the tasks
        already sent to them, for at most ``pool.STOP_GRACE`` seconds).
    """
    from grasplens.database import lock_run, open_run, stored_ids

    out = Path(out)
    given = execute_tasks
    if execute_tasks is None:
        if backend not in BACKENDS:
            raise ConfigError(f"unknown backend {backend!r}; expected one of {', '.join(BACKENDS)}")
        execute_tasks = BACKENDS[backend](address)
        workers = capped_workers(workers, local=backend == "local" or address is None)
    start = time.perf_counter()
    workers = default_workers() if workers is None else workers
    plan = _checked_plan(config, out)
    with lock_run(out):
        check_inputs(out, _stored_plan(out), plan)
        _check_engine(out, execute_tasks)
        name = getattr(execute_tasks, "name", None)
        if name is None:
            name = backend if given is None else getattr(given, "__name__", "?")
        open_run(out, _config_of(plan, execute_tasks), plan=plan.identity(), backend=name)
        total, tasks = plan_batches(plan, stored_ids(out), workers)
        skipped = plan.planned_trials() - total
        outcomes: dict[str, int] = {}
        done = 0
        first = list(islice(tasks, 2))
        tasks = chain(first, tasks)
        if execute_tasks is _run_tasks and workers > 1 and len(first) > 1:
            scenes = [(i, c.name) for i in range(len(plan.objects)) for c in plan.contexts]
            pool = _pool(plan, scenes, workers, out, flush_rows, flush_seconds)
            finished: Iterable[pa.Table | BatchDone] = pool.run(tasks)
        else:
            pool = None
            finished = execute_tasks(plan, tasks, workers)
        buffer = RowBuffer(out, flush_rows, flush_seconds)
        if progress:
            progress(0, total)
        try:
            for batch in finished:
                if isinstance(batch, pa.Table):  # a backend that leaves the writing to this process
                    buffer.add(batch)
                    batch = BatchDone(batch.num_rows, outcome_counts(batch))
                done += batch.rows
                for outcome, count in batch.outcomes.items():
                    outcomes[outcome] = outcomes.get(outcome, 0) + count
                if progress:
                    progress(done, total)
        finally:
            # Also when stopped early (Ctrl-C, an error): the backend stops its workers now, not
            # when the traceback is freed, and what has finished is written.
            close = getattr(finished, "close", None)
            if close is not None:
                close()
            buffer.flush()
    peak = pool.peak_rss if pool is not None else peak_rss()
    return RunStats(total, done, skipped, time.perf_counter() - start, outcomes, peak)


def _checked_plan(config: RunConfig, out: Path) -> RunPlan:
    """``config`` resolved (every object, context and the gripper loaded and checked, once)
    and, for a new ``out``, every scene compiled. Warnings given on the way (a mass guessed
    from the density) are shown only once the plan passed: a refused run shows its error
    alone."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        plan = config.resolve()
        if not (out / "run.json").is_file():
            _check_scenes(plan)  # a new run: nothing is written for a plan that cannot run
    for w in caught:
        warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
    return plan


def _check_scenes(plan: RunPlan) -> None:
    """Compile the scene of every (object, context) of ``plan`` here, before the run writes
    anything: a scene MuJoCo refuses (an element where the object rests, a gripper that does
    not fit a context) ends the command before OUT exists, not in a worker with an empty
    database left behind. The scenes stay in this process's cache (:func:`prepare`), so the
    batches run here and the workers forked from here compile none of them again."""
    for index in range(len(plan.objects)):
        for context in plan.contexts:
            prepare(plan, index, context.name)


_CPU_PHYSICS = "mujoco"  # the engine of a backend that names none (local, ray)


def _physics(execute_tasks: Backend) -> str:
    """The physics engine a backend simulates with (its ``physics``, else CPU MuJoCo)."""
    return str(getattr(execute_tasks, "physics", _CPU_PHYSICS))


def _config_of(plan: RunPlan, execute_tasks: Backend) -> dict:
    """run.json's configuration: the plan's, and the physics engine when it is not CPU MuJoCo
    (a backend's ``physics``), so that a resume with another engine is refused by name."""
    config = plan.config_dict()
    physics = _physics(execute_tasks)
    if physics != _CPU_PHYSICS:
        config["physics"] = physics
    return config


def capped_workers(workers: int | None, *, local: bool = True) -> int | None:
    """``workers``, at most the cores here when they all run on this machine (with a warning)."""
    cores = default_workers()
    if workers is None or not local or workers <= cores:
        return workers
    warnings.warn(
        f"{workers} workers asked for, but this machine has {cores} cores; using {cores}",
        GraspLensWarning,
        stacklevel=3,
    )
    return cores


_ENGINES = {
    _CPU_PHYSICS: "CPU MuJoCo (--backend local or ray)",
    "mujoco_warp": "MuJoCo Warp (--backend warp)",
}


def _check_engine(out: Path, execute_tasks: Backend) -> None:
    """Refuse to resume a database with another physics engine than the one that began it:
    their numerics differ, so the rows would depend on which engine ran which batch."""
    from grasplens.database import read_run_config

    if not (out / "run.json").is_file():
        return
    stored = read_run_config(out).get("physics", _CPU_PHYSICS)
    new = _physics(execute_tasks)
    if stored != new:
        raise ConfigError(
            f"{str(out)!r} was simulated with {_ENGINES.get(stored, stored)}; resume it with the "
            f"same engine, not {_ENGINES.get(new, new)}, or choose a new --out folder"
        )


def _stored_plan(out: Path) -> dict | None:
    """The plan an existing ``out/run.json`` recorded (None for a new folder or an older one)."""
    from grasplens.database import read_run_plan

    if not (out / "run.json").is_file():
        return None
    return read_run_plan(out)

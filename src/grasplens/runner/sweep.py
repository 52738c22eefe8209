"""Running a parameter sweep (seed 003): the samples still missing, in batches, into ``OUT``.

Each sample's parameters come from (seed, id) alone and each trial starts from a reset state,
so the rows do not depend on the batches or the number of workers. Worker processes (a process
pool started as :func:`grasplens.runner.local.start_method` says) run batches and return their
rows; this process writes each finished batch as one part file, under the folder's lock for the
whole run. A kill loses at most the batches in flight; rerunning the same configuration on the
same folder runs exactly the ids not stored. A worker that dies (killed, out of memory) stops
the run with a :class:`~grasplens.errors.SimulationError`; workers die with this process and
never keep its lock. What the samples are is :mod:`grasplens.sim.sweep`; the files,
:mod:`grasplens.database.sweep`.
"""

from __future__ import annotations

import multiprocessing
import os
import signal
import sys
import time
from collections.abc import Callable, Generator, Iterator
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field
from itertools import islice
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa

from grasplens.errors import ConfigError, SimulationError
from grasplens.outcomes import OUTCOMES
from grasplens.runner.config import MAX_SEED
from grasplens.runner.local import capped_workers, default_workers, start_method
from grasplens.sim.scene import Scene
from grasplens.sim.sweep import (
    OBJECT_TYPES,
    SWEEP_VERSION,
    SweepSpace,
    run_sample,
    sweep_samples,
)
from grasplens.sim.trial import TRIAL_VERSION

__all__ = ["BATCH", "MAX_SAMPLES", "SweepConfig", "SweepStats", "run_sweep", "sweep_batch"]

#: Samples per batch (and per part file): small enough that a kill loses little.
BATCH = 64
#: The most samples of one sweep (ids are int64; at ~100 trials/s a million is hours).
MAX_SAMPLES = 10**8


@dataclass(frozen=True)
class SweepConfig:
    """A parameter sweep: ``samples`` samples (ids 0 .. samples-1) of ``seed`` in ``space``."""

    samples: int = 10_000
    seed: int = 0
    space: SweepSpace = field(default_factory=SweepSpace)

    def __post_init__(self) -> None:
        for name, high in (("samples", MAX_SAMPLES), ("seed", MAX_SEED)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int | np.integer):
                raise ConfigError(f"{name}={value!r}; expected an integer from 0 to {high:,}")
            low = 1 if name == "samples" else 0
            if not low <= value <= high:
                raise ConfigError(f"{name}={value:,} is outside {low} .. {high:,}")

    def to_dict(self) -> dict[str, Any]:
        """What run.json records and a resume compares."""
        return {
            "kind": "parameter_sweep",
            "samples": int(self.samples),
            "seed": int(self.seed),
            "space": self.space.to_dict(),
            "sweep_version": SWEEP_VERSION,
            "trial_version": TRIAL_VERSION,
        }


@dataclass
class SweepStats:
    """What a run did: samples planned (missing before it), done now, skipped as stored, wall
    time (s) and the outcome counts of the samples done now."""

    planned: int
    done: int
    skipped: int
    wall_time: float
    outcomes: dict[str, int] = field(default_factory=dict)


_scenes: dict[tuple[SweepSpace, int, int], Scene] = {}  # this process's compiled scenes


def _scene(space: SweepSpace, object_type: int, level: int) -> Scene:
    key = (space, object_type, level)
    if key not in _scenes:
        _scenes[key] = space.build_scene(object_type, level)
    return _scenes[key]


def sweep_batch(config: SweepConfig, ids: np.ndarray) -> pa.Table:
    """Simulate the samples ``ids`` ((n,) int) of ``config``; rows in SWEEP_SCHEMA."""
    from grasplens.database.sweep import SWEEP_SCHEMA

    s = sweep_samples(config.seed, ids, config.space)
    outcomes, reasons = [], []
    for i in range(len(s)):
        scene = _scene(config.space, int(s.object_type[i]), int(s.force[i]))
        result = run_sample(scene, float(s.offset_x_m[i]), float(s.offset_y_m[i]), s.angle[i])
        outcomes.append(result.outcome)
        reasons.append(result.reason)
    columns = {
        "x": s.x,
        "y": s.y,
        "force": s.force,
        "angle": s.angle,
        "object_type": s.object_type,
        "success": np.array([o == "success" for o in outcomes], dtype=bool),
        "sample_id": s.ids,
        "type_name": [OBJECT_TYPES[t] for t in s.object_type.tolist()],
        "offset_x_m": s.offset_x_m,
        "offset_y_m": s.offset_y_m,
        "force_value": s.force_value,
        "outcome": outcomes,
        "reason": reasons,
    }
    return pa.table(
        {n: pa.array(columns[n], type=SWEEP_SCHEMA.field(n).type) for n in SWEEP_SCHEMA.names}
    )


def _batches(missing: np.ndarray) -> Iterator[np.ndarray]:
    for start in range(0, len(missing), BATCH):
        yield missing[start : start + BATCH]


def _start_worker(parent: int | None, lock_file: str) -> None:
    """Set up a worker: it dies with the sweep's process and keeps no copy of the folder's lock.

    A forked worker inherits the lock's descriptor; were the sweep's process killed (SIGKILL),
    its workers would otherwise live on, blocked on the task queue, and keep the folder locked.
    Closing the copy leaves the main process's lock as it is (an flock belongs to the open
    file, which the main process still holds). ``parent``: the pid to outlive, or None when the
    workers' parent is a fork server.
    """
    # SIGTERM ends a worker at once (the CLI's handler, inherited by fork, would raise in the
    # middle of a trial and print a traceback); the main process says how to resume.
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    if sys.platform.startswith("linux"):
        import ctypes

        ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
    if parent is not None and os.getppid() != parent:  # it died before prctl took effect
        os._exit(1)
    try:
        lock = os.stat(lock_file)
    except OSError:
        return
    fds = "/proc/self/fd" if os.path.isdir("/proc/self/fd") else "/dev/fd"
    for name in os.listdir(fds):
        try:
            fd = int(name)
            same = os.path.samestat(os.fstat(fd), lock)
        except (OSError, ValueError):
            continue
        if same:
            os.close(fd)


def _pooled(
    executor: ProcessPoolExecutor, config: SweepConfig, batches: Iterator[np.ndarray], size: int
) -> Generator[pa.Table, None, None]:
    """The tables of ``batches`` as the workers finish them, ``size`` batches in flight."""
    pending: set[Future[pa.Table]] = set()
    while True:
        for ids in islice(batches, size - len(pending)):
            pending.add(executor.submit(sweep_batch, config, ids))
        if not pending:
            return
        finished, pending = wait(pending, return_when=FIRST_COMPLETED)
        for future in finished:
            yield future.result()


def run_sweep(
    config: SweepConfig,
    out: str | Path,
    *,
    workers: int | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> SweepStats:
    """Run (or resume) the sweep ``config`` into the folder ``out``.

    workers : processes (default: the cores here; more than the cores is capped with a
        GraspLensWarning, as simulate does); rows do not depend on it.
    progress : called as progress(done, total) at the start and after each batch.

    Raises
    ------
    DatabaseError
        ``out`` is written by another process, is not a sweep folder, or holds a sweep with
        another configuration (the message names the differing keys).
    SimulationError
        A worker process died (killed, out of memory); the batches finished are stored.
    """
    from grasplens.database import lock_run, open_run
    from grasplens.database.sweep import SAMPLES_DIR, stored_sample_ids, write_samples

    out = Path(out)
    start = time.perf_counter()
    if workers is not None and int(workers) < 1:
        raise ConfigError(f"workers={workers}; expected at least 1")
    capped = capped_workers(None if workers is None else int(workers))
    workers = default_workers() if capped is None else capped
    with lock_run(out) as lock_file:
        open_run(out, config.to_dict(), data_dir=SAMPLES_DIR)
        stored = stored_sample_ids(out)
        every = np.arange(config.samples, dtype=np.int64)
        missing = every[~np.isin(every, stored)]
        total, done = len(missing), 0
        outcomes: dict[str, int] = {}
        if progress:
            progress(0, total)
        executor = None
        finished: Generator[pa.Table, None, None]
        if workers > 1 and total > BATCH:
            method = start_method()
            size = min(workers, -(-total // BATCH))
            executor = ProcessPoolExecutor(
                size,
                mp_context=multiprocessing.get_context(method),
                initializer=_start_worker,
                initargs=(None if method == "forkserver" else os.getpid(), str(lock_file)),
            )
            finished = _pooled(executor, config, _batches(missing), 2 * size)
        else:
            finished = (sweep_batch(config, ids) for ids in _batches(missing))
        try:
            for table in finished:
                write_samples(out, table)
                done += table.num_rows
                for outcome in table.column("outcome").to_pylist():
                    outcomes[outcome] = outcomes.get(outcome, 0) + 1
                if progress:
                    progress(done, total)
        except BrokenProcessPool as exc:
            raise SimulationError(
                f"a sweep worker process died (killed, out of memory, or a crash in native "
                f"code); the {len(stored) + done} samples finished are stored in {str(out)!r}; "
                "rerun the same command with the same --out to simulate the rest"
            ) from exc
        finally:
            finished.close()
            if executor is not None:  # at the end nothing is in flight; on a stop, drop it
                executor.shutdown(wait=done == total, cancel_futures=True)
    ordered = {o: outcomes[o] for o in OUTCOMES if o in outcomes}
    skipped = config.samples - total
    return SweepStats(total, done, skipped, time.perf_counter() - start, ordered)

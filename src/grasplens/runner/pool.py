"""The local process pool: worker processes that run batches and write their rows themselves.

The main process only hands out tasks and keeps the books; each worker buffers the rows of the
batches it ran and writes them to the database (atomically, as every writer does) once it holds
``flush_rows`` of them, once ``flush_seconds`` have passed since its last write, and when it
runs out of tasks. So the main process does not take CPU from the workers while they simulate,
and the last writes of a run happen in parallel. A kill loses at most each worker's buffer,
which a rerun simulates again; a row once written is never lost or written twice (every task
runs once: there are no retries here, unlike Ray).

A worker that raises stops the run with its exception (a worker's traceback is attached as a
note); one that dies (killed, out of memory, a crash in native code) stops it with an error
naming the process. Either way the rows written so far stay, and a rerun resumes.

A run that stops early (Ctrl-C, an error, the caller closing the iterator) hands out no more
tasks: each worker finishes the tasks already sent to it, writes its rows and ends, for at most
``STOP_GRACE`` seconds, after which the rest are terminated (so is everything at a second Ctrl-C).
"""

from __future__ import annotations

import multiprocessing as mp
import multiprocessing.connection
import os
import pickle
import signal
import sys
import time
import traceback
from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from itertools import chain, islice
from typing import TYPE_CHECKING, NoReturn

import pyarrow as pa
import pyarrow.compute as pc

from grasplens.errors import GraspLensError
from grasplens.runner.plan import RunPlan
from grasplens.runner.worker import execute
from grasplens.sim.batch import BatchTask

if TYPE_CHECKING:
    from multiprocessing.connection import Connection
    from multiprocessing.process import BaseProcess

__all__ = ["BatchDone", "RowBuffer", "WritingPool", "outcome_counts", "peak_rss"]

PREFETCH = 2  # tasks queued per worker, so a worker never waits for the main process
STOP_GRACE = 30.0  # seconds a stopped run waits for its workers to write what they finished


@dataclass(frozen=True)
class BatchDone:
    """A batch a worker has run (its rows are buffered or already written by the worker)."""

    rows: int
    outcomes: dict[str, int]


def outcome_counts(table: pa.Table) -> dict[str, int]:
    """{outcome: rows} of a table of trials."""
    counts = pc.value_counts(table.column("outcome")).to_pylist()
    return {c["values"]: c["counts"] for c in counts}


def peak_rss() -> int:
    """Peak resident set size (bytes) of this process (0 where the OS does not say)."""
    try:
        import resource
    except ImportError:  # not POSIX
        return 0
    kib = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return int(kib * (1 if sys.platform == "darwin" else 1024))


def _die_with_parent() -> None:
    """Linux: a worker gets SIGTERM when the main process dies (even by SIGKILL)."""
    try:
        import ctypes

        ctypes.CDLL("libc.so.6").prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG
    except OSError:  # not Linux: workers end when their pipe closes
        pass


class RowBuffer:
    """Finished batches on their way to the database: written once ``flush_rows`` rows are
    held or ``flush_seconds`` have passed since the last write, and on :meth:`flush`."""

    def __init__(self, out: str | os.PathLike[str], flush_rows: int, flush_seconds: float) -> None:
        self.out, self.flush_rows, self.flush_seconds = out, flush_rows, flush_seconds
        self._tables: list[pa.Table] = []
        self._rows = 0
        self._last_write = time.monotonic()

    def add(self, table: pa.Table) -> None:
        self._tables.append(table)
        self._rows += table.num_rows
        if (
            self._rows >= self.flush_rows
            or time.monotonic() - self._last_write > self.flush_seconds
        ):
            self.flush()

    def flush(self) -> None:
        from grasplens.database import write_batch

        # Taken out before the write: a write cut short (Ctrl-C, a kill) loses these rows, to be
        # simulated again on resume, and a flush after it can never write them twice.
        tables, self._tables, self._rows = self._tables, [], 0
        if tables:
            write_batch(self.out, pa.concat_tables(tables))
        self._last_write = time.monotonic()


def _worker(
    plan: RunPlan, out: str, conn: Connection, flush_rows: int, flush_seconds: float
) -> None:  # pragma: no cover - runs in the worker processes (covered by the pool's tests)
    """A worker's life: run tasks from ``conn`` until None, write as it goes, report each one."""
    _die_with_parent()
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the main process's to handle
    # SIGTERM ends a worker at once (the CLI's handler, inherited by fork, would raise in the
    # middle of a trial and print a traceback); the main process says how to resume.
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    buffer = RowBuffer(out, flush_rows, flush_seconds)
    try:
        while (task := conn.recv()) is not None:
            table = execute(plan, task)
            buffer.add(table)
            conn.send(("done", table.num_rows, outcome_counts(table)))
        buffer.flush()
        conn.send(("closed", peak_rss()))
    except BaseException as exc:  # noqa: BLE001 - every failure goes to the main process
        conn.send(("error", _portable(exc), traceback.format_exc()))


def _portable(exc: BaseException) -> BaseException:
    """The exception itself if it survives pickling, else a GraspLensError with its text."""
    try:
        pickle.loads(pickle.dumps(exc))
    except Exception:  # noqa: BLE001 - any failure to pickle
        return GraspLensError(f"{type(exc).__name__}: {exc}")
    return exc


class WritingPool:
    """Worker processes that run :class:`BatchTask` s and write their rows to ``out``.

    method : how the processes start ("fork", "spawn", "forkserver").
    After a run, ``peak_rss`` is the largest resident memory a worker reached (bytes).
    """

    def __init__(
        self,
        plan: RunPlan,
        out: str | os.PathLike[str],
        workers: int,
        method: str,
        flush_rows: int,
        flush_seconds: float,
    ) -> None:
        self.plan = plan
        self.out = str(out)
        self.workers = workers
        self.method = method
        self.flush_rows = flush_rows
        self.flush_seconds = flush_seconds
        self.peak_rss = 0
        self._queue: Iterator[BatchTask] = iter(())  # tasks not yet handed out (made lazily)
        self._stopped: set[Connection] = set()  # connections already told to stop

    def run(self, tasks: Iterable[BatchTask]) -> Iterator[BatchDone]:
        """Run every task once; yields each as it finishes (in any order).

        tasks : taken one at a time as workers need them, so a generator keeps memory flat.
        """
        ctx = mp.get_context(self.method)
        tasks = iter(tasks)
        first = list(islice(tasks, self.workers))
        self._queue, self._stopped = chain(first, tasks), set()
        procs: dict[Connection, BaseProcess] = {}  # connection to the worker → its process
        running: dict[Connection, BaseProcess] = {}  # the same, for the workers not yet closed
        try:
            for _ in range(len(first)):
                here, there = ctx.Pipe()
                # typeshed's get_context(str) returns BaseContext, which declares no Process;
                # every context it really returns (fork, spawn, forkserver) has one.
                proc = ctx.Process(  # type: ignore[attr-defined]
                    target=_worker,
                    args=(self.plan, self.out, there, self.flush_rows, self.flush_seconds),
                    daemon=True,
                )
                proc.start()
                there.close()
                procs[here] = proc
            running.update(procs)
            for conn in procs:
                for _ in range(PREFETCH):
                    self._hand_out(conn)
            yield from self._collect(running)
        except BaseException:  # GeneratorExit included: the caller stopped early
            self._wind_down(running)
            raise
        finally:
            for proc in procs.values():
                if proc.is_alive():
                    proc.terminate()
            for conn, proc in procs.items():
                proc.join()
                conn.close()

    def _hand_out(self, conn: Connection) -> None:
        """Send the next task, or once the queue is empty None (write what you hold, stop)."""
        try:
            task = next(self._queue, None)
            if task is not None:
                conn.send(task)
            elif conn not in self._stopped:
                conn.send(None)
                self._stopped.add(conn)
        except OSError:  # the worker is gone (a broken pipe): its sentinel says how
            pass

    def _wind_down(self, running: dict[Connection, BaseProcess]) -> None:
        """Hand out nothing more, and give each running worker up to STOP_GRACE seconds to
        finish the tasks it was sent and write its rows."""
        self._queue = iter(())
        for conn in running:
            self._hand_out(conn)  # None, to each worker not yet told to stop
        deadline = time.monotonic() + STOP_GRACE
        for conn in running:
            try:
                while conn.poll(max(0.0, deadline - time.monotonic())):
                    if conn.recv()[0] != "done":  # "closed" (its rows written) or "error"
                        break
            except (EOFError, OSError):  # it has died meanwhile
                pass

    def _collect(self, running: dict[Connection, BaseProcess]) -> Iterator[BatchDone]:
        """Read the workers' reports until every worker has closed."""
        while running:
            # Only the running workers' sentinels: a closed worker's would stay ready for ever.
            by_sentinel = {proc.sentinel: conn for conn, proc in running.items()}
            ready = mp.connection.wait([*running, *by_sentinel])
            for conn in ready:
                if conn in running:
                    done = self._message(conn, running)
                    if done is not None:
                        yield done
            for sentinel in ready:
                owner = by_sentinel.get(sentinel) if isinstance(sentinel, int) else None
                if owner is not None and owner in running and not owner.poll():  # no last word
                    self._died(running[owner])

    @staticmethod
    def _died(proc: BaseProcess) -> NoReturn:
        proc.join(timeout=5)
        raise GraspLensError(
            f"worker process {proc.pid} died (exit code {proc.exitcode}) while running a "
            "batch; the rows written so far are kept and a rerun simulates the rest"
        )

    def _message(
        self, conn: Connection, running: dict[Connection, BaseProcess]
    ) -> BatchDone | None:
        """Act on one report: a finished batch (returned), a goodbye, or an error (raised)."""
        try:
            kind, *body = conn.recv()
        except (EOFError, OSError):  # OSError: it died with a task unread in its pipe (a reset)
            self._died(running[conn])
        if kind == "done":
            self._hand_out(conn)
            return BatchDone(*body)
        if kind == "closed":
            self.peak_rss = max(self.peak_rss, body[0])
            del running[conn]
            return None
        exc, text = body
        if not isinstance(exc, GraspLensError):
            exc.add_note(f"in worker process {running[conn].pid}:\n{text}")
        raise exc

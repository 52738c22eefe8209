"""One writer per output folder: an exclusive lock on ``OUT/.lock``, held for a whole run.

:func:`lock_run` takes the lock before anything in ``OUT`` is written or cleaned and keeps it
until the run ends (also on an error or Ctrl-C). A second writer on the same folder fails at
once, naming the process that holds it (the lock file records its pid, host and start time).
The lock is ``fcntl.flock`` (Linux, macOS): the kernel releases it when the holding process
dies, even by SIGKILL, so a killed run never blocks the next one. Worker processes of the
holder (forked or spawned pool workers, Ray tasks) never take it; the main process holds it
for them. Not a lock on reading: readers never wait. File systems without ``flock`` support
(some network mounts) give no protection. Writing itself is :mod:`grasplens.database.writer`.
"""

from __future__ import annotations

import datetime as _dt
import errno
import fcntl
import json
import os
import socket
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

from grasplens.database.layout import LOCK_FILE, check_output_folder
from grasplens.errors import DatabaseError

__all__ = ["LOCK_FILE", "LockInfo", "holds_lock", "lock_run", "writer_of"]

# A failed try is repeated for this long before the folder counts as busy: the holder writes its
# pid just after it takes the lock, and a reader's probe (writer_of) holds it for microseconds.
_RETRY_SECONDS = 0.3
_RETRY_STEP = 0.02


@dataclass(frozen=True)
class LockInfo:
    """Who holds (or last held) the lock of a folder, as recorded in its lock file."""

    pid: int | None
    host: str | None
    started: str | None

    def describe(self) -> str:
        """``process 123 on host 'h' (started 2024-01-01T00:00:00+00:00)``."""
        if self.pid is None:
            return "another process (it has not recorded its id yet)"
        text = f"process {self.pid}"
        if self.host and self.host != socket.gethostname():
            text += f" on host {self.host!r}"
        if self.started:
            text += f" (started {self.started})"
        return text


@dataclass(frozen=True)
class _Held:
    fd: int
    pid: int
    thread: int


# Locks this process holds, by lock-file path: a flock on a second descriptor of the same file
# would conflict with our own, so "do I hold it?" is answered here. Entries of a forked child
# name its parent's pid and so do not count as held in the child.
_HELD: dict[str, _Held] = {}
_HELD_GUARD = threading.Lock()


def _lock_path(out: str | os.PathLike[str]) -> Path:
    return Path(os.path.realpath(out)) / LOCK_FILE


def _read_info(path: Path) -> LockInfo:
    try:
        doc = json.loads(path.read_text(encoding="utf-8") or "{}")
    except (OSError, UnicodeDecodeError, json.JSONDecodeError):
        doc = {}
    if not isinstance(doc, dict):
        doc = {}
    pid = doc.get("pid")
    return LockInfo(
        pid=pid if isinstance(pid, int) else None,
        host=doc.get("host") if isinstance(doc.get("host"), str) else None,
        started=doc.get("started") if isinstance(doc.get("started"), str) else None,
    )


def _open(path: Path) -> int:
    flags = os.O_RDWR | os.O_CREAT | getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_CLOEXEC", 0)
    try:
        return os.open(path, flags, 0o644)
    except OSError as exc:
        raise DatabaseError(
            f"cannot create the lock file {str(path)!r}: {exc}; expected a writable output folder"
        ) from exc


def _try_flock(fd: int, operation: int) -> bool:
    """Whether ``operation`` (LOCK_EX or LOCK_SH) was taken within the retry time."""
    deadline = time.monotonic() + _RETRY_SECONDS
    while True:
        try:
            fcntl.flock(fd, operation | fcntl.LOCK_NB)
            return True
        except OSError as exc:
            if exc.errno not in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
                raise DatabaseError(f"cannot lock the output folder: {exc}") from exc
        if time.monotonic() >= deadline:
            return False
        time.sleep(_RETRY_STEP)


def holds_lock(out: str | os.PathLike[str]) -> bool:
    """Whether this process (this thread) holds the lock of ``out`` through :func:`lock_run`."""
    held = _HELD.get(str(_lock_path(out)))
    return held is not None and held.pid == os.getpid() and held.thread == threading.get_ident()


@contextmanager
def lock_run(out: str | os.PathLike[str]) -> Iterator[Path]:
    """Hold the exclusive write lock of the output folder ``out`` for the ``with`` block.

    Creates ``out`` (and its hidden lock file ``out/.lock``) if missing. Re-entrant in the
    same thread; released at the end of the block, also on an exception or KeyboardInterrupt,
    and by the kernel if the process dies. Yields the lock file's path.

    Raises
    ------
    DatabaseError
        Another live process holds the lock (the message names its pid and start time); or
        ``out`` is a file, a non-empty folder that is not a grasplens output, or not writable.
    """
    path = _lock_path(out)
    key = str(path)
    if holds_lock(out):  # re-entered: the outer block releases it
        yield path
        return

    check_output_folder(Path(out), allow=(LOCK_FILE,))
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise DatabaseError(f"cannot create output folder {str(out)!r}: {exc}") from exc
    fd = _open(path)
    try:
        if not _try_flock(fd, fcntl.LOCK_EX):
            raise DatabaseError(
                f"{str(out)!r} is being written by {_read_info(path).describe()}; wait for it "
                "to finish or choose another --out"
            )
        started = _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds")
        info = {"pid": os.getpid(), "host": socket.gethostname(), "started": started}
        os.ftruncate(fd, 0)
        os.pwrite(fd, (json.dumps(info) + "\n").encode(), 0)
    except BaseException:
        os.close(fd)
        raise
    held = _Held(fd=fd, pid=os.getpid(), thread=threading.get_ident())
    with _HELD_GUARD:
        _HELD[key] = held
    try:
        yield path
    finally:
        with _HELD_GUARD:
            _HELD.pop(key, None)
        try:
            # Unlock explicitly: forked workers share this descriptor, and closing our copy
            # alone would leave the lock held while any of them lives.
            fcntl.flock(fd, fcntl.LOCK_UN)
        finally:
            os.close(fd)


def writer_of(out: str | os.PathLike[str]) -> LockInfo | None:
    """The process writing ``out`` now, or None when no live process holds its lock.

    Probes with a shared lock held for microseconds (a writer starting at that moment retries),
    and never creates the lock file. This process's own lock counts as a writer.
    """
    path = _lock_path(out)
    held = _HELD.get(str(path))
    if held is not None and held.pid == os.getpid():
        return _read_info(path)
    try:
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_CLOEXEC", 0))
    except OSError:
        return None
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
        except OSError:
            return _read_info(path)
        fcntl.flock(fd, fcntl.LOCK_UN)
        return None
    finally:
        os.close(fd)

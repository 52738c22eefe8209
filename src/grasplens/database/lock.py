"""One writer per output folder: an exclusive lock on the folder ``OUT`` itself, held for a run.

:func:`lock_run` takes the lock before anything in ``OUT`` is written or cleaned and keeps it
until the run ends (also on an error or Ctrl-C). A second writer on the same folder fails at
once, naming the process that holds it (the hidden file ``OUT/.lock`` records its pid, host and
start time). The lock is ``fcntl.flock`` on a descriptor of the folder ``OUT`` (Linux, macOS),
not on ``OUT/.lock``: a user who deletes the lock file during a run deletes only the holder's
name, never the lock, so a second writer is still refused. The kernel releases the lock when
the holding process dies, even by SIGKILL, so a killed run never blocks the next one. Before
every commit a writer checks that ``OUT`` is still the folder it locked
(:func:`check_writer`), so a folder moved away and made anew under the same name is not written
by two runs either. Worker processes of the holder (forked or spawned pool workers, Ray tasks)
never take the lock; the main process holds it for them. Not a lock on reading: readers never
wait. On a file system that cannot lock folders the lock falls back to ``OUT/.lock`` itself;
one without ``flock`` support at all (some network mounts) gives no protection. Writing itself
is :mod:`grasplens.database.writer`.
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

__all__ = [
    "LOCK_FILE",
    "FolderBusyError",
    "LockInfo",
    "check_writer",
    "holds_lock",
    "lock_run",
    "writer_of",
]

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
    #: The lock file is gone (deleted by hand during the run): the holder cannot be named.
    deleted: bool = False

    def describe(self) -> str:
        """``process 123 on host 'h' (started 2024-01-01T00:00:00+00:00)``."""
        if self.deleted:
            return f"another process (its lock file {LOCK_FILE} was deleted, so it is not named)"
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
    fd: int  # the locked descriptor (the folder's, or the lock file's as a fallback)
    info_fd: int  # the lock file's, which records the holder
    pid: int
    thread: int
    folder: tuple[int, int]  # (st_dev, st_ino) of the folder locked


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
    except FileNotFoundError:
        return LockInfo(None, None, None, deleted=True)
    except (OSError, UnicodeDecodeError, json.JSONDecodeError, RecursionError):
        doc = {}  # not a lock file a run wrote: its holder is not named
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


def _open_folder(folder: Path) -> int | None:
    """A read-only descriptor of ``folder`` for flock, or None where folders cannot be opened."""
    flags = os.O_RDONLY | getattr(os, "O_DIRECTORY", 0) | getattr(os, "O_CLOEXEC", 0)
    try:
        return os.open(folder, flags)
    except OSError:
        return None


# errno values of a file system that cannot flock a folder (the lock falls back to the file).
_NO_FOLDER_LOCK = {errno.EBADF, errno.EINVAL, errno.ENOLCK, getattr(errno, "EOPNOTSUPP", -1)}


class _Unsupported(Exception):
    """flock is not supported on this descriptor."""


def _try_flock(fd: int, operation: int, *, fallback: bool = False) -> bool:
    """Whether ``operation`` (LOCK_EX or LOCK_SH) was taken within the retry time.

    fallback : raise :class:`_Unsupported` instead of an error when the descriptor cannot be
        locked at all (a folder on a file system that locks only files).
    """
    deadline = time.monotonic() + _RETRY_SECONDS
    while True:
        try:
            fcntl.flock(fd, operation | fcntl.LOCK_NB)
            return True
        except OSError as exc:
            if fallback and exc.errno in _NO_FOLDER_LOCK:
                raise _Unsupported from exc
            if exc.errno not in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
                raise DatabaseError(f"cannot lock the output folder: {exc}") from exc
        if time.monotonic() >= deadline:
            return False
        time.sleep(_RETRY_STEP)


def _identity(st: os.stat_result) -> tuple[int, int]:
    return st.st_dev, st.st_ino


def holds_lock(out: str | os.PathLike[str]) -> bool:
    """Whether this process (this thread) holds the lock of ``out`` through :func:`lock_run`."""
    held = _HELD.get(str(_lock_path(out)))
    return held is not None and held.pid == os.getpid() and held.thread == threading.get_ident()


def _created_folders(folder: Path) -> list[Path]:
    """The folders ``mkdir(parents=True)`` of ``folder`` would create, deepest first."""
    missing = []
    while not folder.exists() and folder != folder.parent:
        missing.append(folder)
        folder = folder.parent
    return missing


class FolderBusyError(DatabaseError):
    """Another live process holds the write lock of the folder."""


def _busy(out: str | os.PathLike[str], path: Path) -> DatabaseError:
    return FolderBusyError(
        f"{str(out)!r} is being written by {_read_info(path).describe()}; wait for it to finish "
        "or choose another --out"
    )


def _make_folder(out: str | os.PathLike[str], folder: Path) -> None:
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise DatabaseError(f"cannot create output folder {str(out)!r}: {exc}") from exc


def _same_folder(fd: int, folder: Path) -> bool:
    try:
        return _identity(os.fstat(fd)) == _identity(os.stat(folder))
    except OSError:  # removed meanwhile
        return False


def _lock_folder(out: str | os.PathLike[str], folder: Path, path: Path) -> tuple[int, int]:
    """Create ``folder`` if missing and take its exclusive lock (or, where folders cannot be
    locked, its lock file's); the locked descriptor and the lock file's descriptor (the same
    one in the fallback)."""
    for _attempt in range(5):
        _make_folder(out, folder)
        fd = _open_folder(folder)
        if fd is None:
            break
        try:
            if not _try_flock(fd, fcntl.LOCK_EX, fallback=True):
                raise _busy(out, path)
            # The lock is on what the name meant when opened: is it the folder it means now?
            if _same_folder(fd, folder):
                return fd, _open(path)
        except _Unsupported:
            os.close(fd)
            break
        except BaseException:
            os.close(fd)
            raise
        os.close(fd)  # removed or replaced meanwhile (a refused run's cleanup): again
    _make_folder(out, folder)
    fd = _open(path)
    try:
        if not _try_flock(fd, fcntl.LOCK_EX):
            raise _busy(out, path)
    except BaseException:
        os.close(fd)
        raise
    return fd, fd


@contextmanager
def lock_run(out: str | os.PathLike[str]) -> Iterator[Path]:
    """Hold the exclusive write lock of the output folder ``out`` for the ``with`` block.

    Creates ``out`` (and its hidden lock file ``out/.lock``, which names the holder) if
    missing; a folder created here that holds nothing but the lock file when the block ends
    (the run was refused before it wrote anything) is removed again. Re-entrant in the same
    thread; released at the end of the block, also on an exception or KeyboardInterrupt, and
    by the kernel if the process dies. Yields the lock file's path.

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
    created = _created_folders(path.parent)
    fd, info_fd = _lock_folder(out, path.parent, path)
    try:
        started = _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds")
        info = {"pid": os.getpid(), "host": socket.gethostname(), "started": started}
        os.ftruncate(info_fd, 0)
        os.pwrite(info_fd, (json.dumps(info) + "\n").encode(), 0)
        folder = _identity(os.fstat(fd)) if fd != info_fd else _identity(os.stat(path.parent))
    except BaseException:
        _release(fd, info_fd)
        raise
    held = _Held(fd, info_fd, os.getpid(), threading.get_ident(), folder)
    with _HELD_GUARD:
        _HELD[key] = held
    try:
        yield path
    finally:
        with _HELD_GUARD:
            _HELD.pop(key, None)
        try:
            _remove_created(created, path)
        finally:
            _release(fd, info_fd)


def _release(fd: int, info_fd: int) -> None:
    try:
        # Unlock explicitly: forked workers share this descriptor, and closing our copy alone
        # would leave the lock held while any of them lives.
        fcntl.flock(fd, fcntl.LOCK_UN)
    finally:
        os.close(fd)
        if info_fd != fd:
            os.close(info_fd)


def _remove_created(created: list[Path], path: Path) -> None:
    """Remove the folders :func:`lock_run` created when they hold nothing a run wrote (only
    the lock file, which is ours to remove while we hold the lock)."""
    if not created:
        return
    try:
        if {p.name for p in path.parent.iterdir()} - {LOCK_FILE}:
            return
        path.unlink(missing_ok=True)
        for folder in created:
            folder.rmdir()
    except OSError:
        pass  # something else is there now (or the folder is not ours to remove): keep it


def check_writer(out: str | os.PathLike[str]) -> None:
    """Refuse to commit into ``out`` when it is no longer the folder this run locked.

    Called before every commit by the writers (:func:`grasplens.database.write_batch`, the
    sweep's ``write_samples``), in the process holding the lock and in the pool workers it
    forked (which inherit what it locked). A process that never locked ``out`` (a spawned
    worker, a direct API call) is not checked. The holder also writes its lock file again if a
    user deleted it, so that a second writer is told who holds the folder.

    Raises
    ------
    DatabaseError
        ``out`` was moved, deleted or replaced since the lock was taken.
    """
    path = _lock_path(out)
    held = _HELD.get(str(path))
    if held is None:
        return
    try:
        now = _identity(os.stat(path.parent))
    except OSError:
        now = None
    if now != held.folder:
        raise DatabaseError(
            f"{str(out)!r} is no longer the folder this run locked (it was moved, deleted or "
            "replaced while the run wrote it); nothing more is written there. Put the folder "
            "back and rerun the same command to resume, or choose a new --out"
        )
    if held.pid == os.getpid() and held.fd != held.info_fd and not path.exists():
        try:  # a user deleted the holder's name: record it again
            fd = _open(path)
        except DatabaseError:
            return
        try:
            os.write(fd, os.pread(held.info_fd, 4096, 0))
        except OSError:
            pass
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
    fd = _open_folder(path.parent)
    if fd is not None:
        try:
            fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
        except OSError as exc:
            if exc.errno not in _NO_FOLDER_LOCK:
                return _read_info(path)
        else:  # nobody holds the folder: not a writer, whatever the lock file says
            fcntl.flock(fd, fcntl.LOCK_UN)
            return None
        finally:
            os.close(fd)
    try:  # a file system that locks files only: the fallback lock is on the lock file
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

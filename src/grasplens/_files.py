"""Files that appear whole or not at all, and the folder grasplens caches computed results in.

Every file grasplens writes by rename goes through :func:`atomic_writer` (or
:func:`write_atomic` for bytes already in memory): the content goes to a hidden temp file in the
target's own folder (same file system, so the rename is atomic), is flushed and fsynced, and
replaces the target with ``os.replace``; the folder is then fsynced so the rename survives a
power loss. A reader, or a process killed at any moment, sees the old file or the new one, never
half of either; a write that raises removes its temp file. A process killed mid-write leaves its
temp file (named ``.tmp-<8 hex>-<name>``) behind: hidden, and ignored by every reader.
:func:`cache_directory` is the one place the cache folder is chosen; :func:`size_beyond` is how
a reader refuses a file too large to read before reading it (each reader raises its own error).
Not for appending to files nor for locking (see :mod:`grasplens.database.lock`); errors are the
plain ``OSError`` of the operation that failed, for the caller to wrap with what it was writing.
"""

from __future__ import annotations

import os
import stat
import uuid
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import BinaryIO

__all__ = [
    "CACHE_ENV_VAR",
    "TEMP_PREFIX",
    "atomic_writer",
    "cache_directory",
    "fsync_dir",
    "size_beyond",
    "write_atomic",
]

#: Name prefix of the temp files :func:`atomic_writer` writes beside their target.
TEMP_PREFIX = ".tmp-"

#: Environment variable naming the cache folder (used when no folder is passed).
CACHE_ENV_VAR = "GRASPLENS_CACHE_DIR"


def cache_directory(cache_dir: str | os.PathLike[str] | None = None) -> Path:
    """The folder of grasplens' on-disk caches (convex decompositions, stable poses).

    ``cache_dir`` when given, else ``$GRASPLENS_CACHE_DIR`` when set and not empty, else
    ``~/.cache/grasplens/convex``; ``~`` is expanded. The folder is not created here.
    """
    if cache_dir is not None:
        return Path(cache_dir).expanduser()
    env = os.environ.get(CACHE_ENV_VAR)
    if env:
        return Path(env).expanduser()
    return Path.home() / ".cache" / "grasplens" / "convex"


def size_beyond(path: str | os.PathLike[str], limit: int) -> int | None:
    """The size in bytes of the regular file ``path`` when it is larger than ``limit``, else None.

    None also for a folder, a missing file or one that cannot be stat'ed: reading it then says
    why. For refusing a file unread; the caller raises its own error naming the file, this size
    and its limit.
    """
    try:
        info = os.stat(path)
    except OSError:
        return None
    return info.st_size if stat.S_ISREG(info.st_mode) and info.st_size > limit else None


def fsync_dir(path: str | os.PathLike[str]) -> None:
    """Make the renames done in folder ``path`` durable (a no-op where folders cannot be opened).

    A process killed by SIGKILL does not need this; a power loss after ``os.replace`` does.
    """
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


@contextmanager
def atomic_writer(path: str | os.PathLike[str], *, prefix: str = TEMP_PREFIX) -> Iterator[BinaryIO]:
    """A binary file handle whose content replaces ``path`` when the ``with`` block ends.

    The handle writes to ``<folder>/<prefix><8 hex>-<name>``; on a clean exit it is flushed,
    fsynced and renamed onto ``path``, then the folder is fsynced. When the block (or the
    rename) raises, the temp file is removed, ``path`` is left as it was and the exception
    propagates. The folder must exist.

    Raises
    ------
    OSError
        The temp file cannot be created or written, or the rename fails.
    """
    target = Path(path)
    tmp = target.parent / f"{prefix}{uuid.uuid4().hex[:8]}-{target.name}"
    try:
        with open(tmp, "xb") as handle:
            yield handle
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(tmp, target)
    except BaseException:
        try:
            tmp.unlink(missing_ok=True)
        except OSError:
            pass  # the folder itself is what failed; nothing was left behind
        raise
    fsync_dir(target.parent)


def write_atomic(
    path: str | os.PathLike[str], data: bytes | str, *, prefix: str = TEMP_PREFIX
) -> Path:
    """Replace ``path`` with ``data`` (``str`` is written as UTF-8) atomically; ``path``.

    See :func:`atomic_writer`. Raises ``OSError`` when the file cannot be written.
    """
    payload = data.encode("utf-8") if isinstance(data, str) else data
    with atomic_writer(path, prefix=prefix) as handle:
        handle.write(payload)
    return Path(path)

"""The objects' on-disk cache: which folder, how a file is named, how it is written.

Convex decompositions (:mod:`grasplens.objects.decomposition`) and stable poses
(:mod:`grasplens.objects.stable_poses`) are computed once per machine and kept in
:func:`cache_directory` (``$GRASPLENS_CACHE_DIR``, default ``~/.cache/grasplens/convex``). A
file is named by its kind and the sha256 of a JSON key that holds everything its content depends
on (mesh hash, method, parameters, library version), so a changed input never reads a stale
file; files appear atomically, so concurrent workers never read half of one. What is stored and
how it is read back stays with each module. Not for grasp databases (see
:mod:`grasplens.database`).
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Callable, Mapping
from os import PathLike
from pathlib import Path
from typing import Any, BinaryIO

from grasplens._files import CACHE_ENV_VAR, atomic_writer, cache_directory

__all__ = ["CACHE_ENV_VAR", "cache_directory", "cache_file", "write_cache"]


def cache_file(
    kind: str,
    key: Mapping[str, Any],
    suffix: str,
    cache_dir: str | PathLike[str] | None = None,
) -> Path:
    """``<cache folder>/<kind>-<first 32 hex of sha256(key as sorted JSON)><suffix>``.

    kind : what the file holds (``"coacd"``, ``"stable-poses"``). key : JSON-serialisable.
    cache_dir : the folder; default :func:`cache_directory`'s.
    """
    digest = hashlib.sha256(json.dumps(dict(key), sort_keys=True).encode()).hexdigest()
    return cache_directory(cache_dir) / f"{kind}-{digest[:32]}{suffix}"


def write_cache(file: Path, write: Callable[[BinaryIO], object]) -> None:
    """Create the cache folder if needed and replace ``file`` atomically with what ``write``
    writes to the binary handle it is given.

    Raises
    ------
    OSError
        The folder or the file cannot be written (callers decide whether that matters: a cache
        that cannot be written only makes the next run slower).
    """
    file.parent.mkdir(parents=True, exist_ok=True)
    with atomic_writer(file) as handle:
        write(handle)

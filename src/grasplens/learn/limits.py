"""Limits on the model files grasplens reads from users, checked before anything is parsed.

A model file may come from anyone: a colleague, a download, a crafted attachment. Before a
byte of one is parsed, its size on disk, a zip archive's member count and each member's
uncompressed size (from the archive's directory, which :mod:`zipfile` never reads past), and a
JSON document's size, nesting and number of arrays/objects (a scan of its bytes) are checked
against the constants below, each far beyond what ``grasplens train``, ``train-fnn`` or
``plan-session`` write. A 204 kB skops file whose ``schema.json`` expands to 200 MB of ``{}``
(a minute and 5.7 GB to parse) is refused in milliseconds, in one line naming the file, the
member, its size and the limit. Not for checking what a file holds once parsed (see
:mod:`grasplens.learn.persistence` and :mod:`grasplens.learn.fnn_files`).
"""

from __future__ import annotations

import json
import struct
import zipfile
import zlib
from pathlib import Path
from typing import Any

from grasplens._files import size_beyond
from grasplens._json_shape import json_shape
from grasplens.errors import LearnError

__all__ = [
    "MAX_JSON_CONTAINERS",
    "MAX_JSON_NESTING",
    "MAX_MEMBER_BYTES",
    "MAX_MODEL_FILE_BYTES",
    "MAX_SCHEMA_BYTES",
    "MAX_UNCOMPRESSED_BYTES",
    "MAX_ZIP_MEMBERS",
    "check_file_size",
    "check_zip_members",
    "human_size",
    "json_shape",
    "parse_json_limited",
    "read_json_limited",
]

#: Largest model file read (skops archive, model.pt): 2 GiB on disk.
MAX_MODEL_FILE_BYTES = 2 * 1024**3
#: Most members of a model's zip archive (a 100-tree random forest has about 500).
MAX_ZIP_MEMBERS = 10_000
#: Largest uncompressed member of a model's zip archive (one array): 1 GiB.
MAX_MEMBER_BYTES = 1024**3
#: Largest sum of the uncompressed members of a model's zip archive: 4 GiB.
MAX_UNCOMPRESSED_BYTES = 4 * 1024**3
#: Largest ``schema.json`` of a skops file: 16 MiB (a 100-tree random forest's is 1.5 MiB).
MAX_SCHEMA_BYTES = 16 * 1024**2
#: Deepest nesting of arrays/objects in a JSON model document (skops' SVC schema: 23).
MAX_JSON_NESTING = 64
#: Most arrays and objects in a JSON model document (a 100-tree forest's schema: about 6,000;
#: a 10,000-trial plan-session's session.json: about 10^6).
MAX_JSON_CONTAINERS = 4_000_000

#: Compression methods a model archive's members may use: what skops and torch.save write
#: (zipfile inflates bzip2 and lzma members in one unbounded call).
_METHODS = frozenset({zipfile.ZIP_STORED, zipfile.ZIP_DEFLATED})
#: Bytes inflated at a time by :func:`_inflates_beyond`.
_INFLATE_BYTES = 1024**2
_LOCAL_HEADER = struct.Struct("<4s22xHH")  # signature, ..., file name and extra field lengths


def human_size(n: int, constant: str | None = None) -> str:
    """``209,715,200 bytes (200 MiB)``: exact bytes and a rounded binary unit; with the name of
    the limit ``constant``: ``16,777,216 bytes (16 MiB, MAX_SCHEMA_BYTES)``."""
    notes = [constant] if constant else []
    for unit, scale in (("GiB", 1024**3), ("MiB", 1024**2), ("KiB", 1024)):
        if n >= scale:
            notes.insert(0, f"{n / scale:.3g} {unit}")
            break
    return f"{n:,} bytes" + (f" ({', '.join(notes)})" if notes else "")


def check_file_size(path: Path, limit: int, constant: str, what: str) -> None:
    """Raise LearnError naming the file, its size and ``limit`` (``constant`` is the limit's
    name) when the file ``path`` is larger (:func:`grasplens._files.size_beyond`); folders and
    unreadable files pass (their read says why)."""
    size = size_beyond(path, limit)
    if size is not None:
        raise LearnError(
            f"{what} '{path}' is {human_size(size)}; expected at most "
            f"{human_size(limit, constant)}; not a file grasplens writes"
        )


def check_zip_members(
    path: Path,
    archive: zipfile.ZipFile,
    *,
    what: str = "model file",
    limits: dict[str, tuple[int, str]] | None = None,
) -> None:
    """Refuse ``archive`` (the zip file ``path``) when it has more than :data:`MAX_ZIP_MEMBERS`
    members, a member larger than :data:`MAX_MEMBER_BYTES` uncompressed (or than the limit of
    ``limits[name] = (limit, its constant's name)`` for a named member), or more than
    :data:`MAX_UNCOMPRESSED_BYTES` in all.

    The sizes are those the archive's directory declares; a member may lie (1.5 MB deflated
    can declare 100 bytes and inflate to 1.5 GB, which ``archive.read`` would inflate whole
    before cutting it to size), so each deflated member is then inflated here, a MiB at a
    time, and refused once it outgrows its declared size. Members compressed otherwise than
    stored or deflated, or encrypted, are refused.
    """
    limits = limits or {}
    members = archive.infolist()
    if len(members) > MAX_ZIP_MEMBERS:
        raise LearnError(
            f"{what} '{path}' is a zip archive of {len(members):,} members; expected at most "
            f"{MAX_ZIP_MEMBERS:,} (MAX_ZIP_MEMBERS); not a file grasplens writes"
        )
    total = 0
    for info in members:
        limit, constant = limits.get(info.filename, (MAX_MEMBER_BYTES, "MAX_MEMBER_BYTES"))
        if info.file_size > limit:
            raise LearnError(
                f"{what} '{path}': member '{info.filename}' is {human_size(info.file_size)} "
                f"uncompressed, {info.compress_size:,} bytes in the archive; expected at "
                f"most {human_size(limit, constant)}; not a file grasplens writes"
            )
        if info.compress_type not in _METHODS or info.flag_bits & 0x1:
            method = "encrypted" if info.flag_bits & 0x1 else f"method {info.compress_type}"
            raise LearnError(
                f"{what} '{path}': member '{info.filename}' is {method}; expected stored or "
                "deflated members; not a file grasplens writes"
            )
        total += info.file_size
    if total > MAX_UNCOMPRESSED_BYTES:
        raise LearnError(
            f"{what} '{path}': its {len(members):,} members are {human_size(total)} "
            f"uncompressed; expected at most "
            f"{human_size(MAX_UNCOMPRESSED_BYTES, 'MAX_UNCOMPRESSED_BYTES')}; not a file grasplens "
            "writes"
        )
    for info in members:
        if info.compress_type == zipfile.ZIP_DEFLATED and _inflates_beyond(path, archive, info):
            raise LearnError(
                f"{what} '{path}': member '{info.filename}' declares {human_size(info.file_size)} "
                f"uncompressed but inflates to more; not a file grasplens writes"
            )


def _inflates_beyond(path: Path, archive: zipfile.ZipFile, info: zipfile.ZipInfo) -> bool:
    """Whether the deflated member ``info`` of ``archive`` inflates to more than its declared
    ``file_size`` (inflated :data:`_INFLATE_BYTES` at a time, stopping there)."""
    fp = archive.fp
    assert fp is not None, f"the archive of '{path}' is open"
    fp.seek(info.header_offset)
    header = fp.read(_LOCAL_HEADER.size)
    if len(header) != _LOCAL_HEADER.size or header[:4] != b"PK\x03\x04":
        raise zipfile.BadZipFile(f"member '{info.filename}' has no local header")
    name_length, extra_length = _LOCAL_HEADER.unpack(header)[1:]
    fp.seek(info.header_offset + _LOCAL_HEADER.size + name_length + extra_length)
    inflater = zlib.decompressobj(-zlib.MAX_WBITS)  # a zip member's raw deflate stream
    left, inflated, pending = info.compress_size, 0, b""
    try:
        while not inflater.eof:
            if not pending:
                pending = fp.read(min(_INFLATE_BYTES, left)) if left > 0 else b""
                left -= len(pending)
                if not pending:
                    break  # truncated: zipfile's read says so
            inflated += len(inflater.decompress(pending, _INFLATE_BYTES))
            pending = inflater.unconsumed_tail
            if inflated > info.file_size:
                return True
    except zlib.error as exc:
        raise zipfile.BadZipFile(f"member '{info.filename}' is not deflate data: {exc}") from exc
    return False


def parse_json_limited(
    data: bytes, name: str, *, max_nesting: int = MAX_JSON_NESTING,
    max_containers: int = MAX_JSON_CONTAINERS,
) -> Any:  # fmt: skip
    """Parse JSON ``data`` (named ``name`` in messages) after checking its nesting and its
    number of arrays/objects.

    Raises
    ------
    LearnError
        Nested deeper than ``max_nesting``, more than ``max_containers`` arrays/objects, not
        UTF-8 or not valid JSON.
    """
    shape = json_shape(data)
    depth, containers = shape.depth, shape.containers
    if depth > max_nesting:
        raise LearnError(
            f"{name} nests arrays/objects {depth:,} levels deep; expected at most {max_nesting} "
            "(MAX_JSON_NESTING)"
        )
    if containers > max_containers:
        raise LearnError(
            f"{name} holds {containers:,} arrays/objects; expected at most {max_containers:,} "
            "(MAX_JSON_CONTAINERS)"
        )
    try:
        return json.loads(data)
    except (ValueError, RecursionError) as exc:  # JSONDecodeError and bad UTF-8 are ValueErrors
        reason = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise LearnError(f"{name} is not valid JSON: {reason}") from exc


def read_json_limited(path: Path, limit: int, constant: str, what: str) -> Any:
    """Read and parse the JSON file ``path`` (``what``: how messages name it) after checking its
    size against ``limit`` (named ``constant``), then as :func:`parse_json_limited`.

    Raises
    ------
    LearnError
        The file is larger than ``limit``, cannot be read, or fails :func:`parse_json_limited`.
    """
    check_file_size(path, limit, constant, what)
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        raise LearnError(f"{what} '{path}' does not exist") from None
    except IsADirectoryError:
        raise LearnError(f"{what} '{path}' is a folder; expected a JSON file") from None
    except OSError as exc:
        raise LearnError(f"cannot read {what} '{path}': {exc.strerror or exc}") from exc
    return parse_json_limited(data, f"{what} '{path}'")

"""Where things live in an output folder: ``run.json``, ``trials/`` and its partition folders.

Shared by the writer and the reader so both agree on names, encodings and the run's plan.
``trials/`` is a hive dataset ``object=<o>/gripper=<g>/context=<c>/``; values are URI-encoded
(``table:0`` is stored as ``context=table%3A0``), which pyarrow's default
``segment_encoding="uri"`` decodes back.
Plain ``ds.dataset(OUT / "trials", partitioning="hive")`` infers partition types, so a name such
as ``"12"`` reads back as an integer there; :func:`trials_dataset` declares them strings. Every
part file carries Parquet page checksums (:data:`PARQUET_WRITE_OPTIONS`), and
:func:`trials_dataset` verifies them on every read.
"""

from __future__ import annotations

import json
import os
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any
from urllib.parse import quote, unquote

import pyarrow as pa

# Temp files (grasplens._files' TEMP_PREFIX) start with '.', which pyarrow.dataset ignores, so a
# half-written file is invisible.
from grasplens._files import TEMP_PREFIX, size_beyond
from grasplens.database.schema import PARTITION_COLUMNS, TRIAL_SCHEMA
from grasplens.errors import DatabaseError

if TYPE_CHECKING:  # imported on use: pyarrow.dataset loads pandas, which a writer never needs
    import pyarrow.dataset as ds

__all__ = [
    "LOCK_FILE",
    "PARQUET_WRITE_OPTIONS",
    "PLAN_KEYS",
    "MAX_RUN_FILE_BYTES",
    "RUN_FILE",
    "RUN_FORMAT",
    "RUN_FORMAT_VERSION",
    "START_LEFTOVERS",
    "TEMP_PREFIX",
    "TRIALS_DIR",
    "check_output_folder",
    "check_partition_names",
    "check_plan",
    "data_folder",
    "is_hidden",
    "part_file_partition",
    "partition_dir",
    "read_run_file",
    "run_plan",
    "trials_dataset",
]

RUN_FILE = "run.json"
RUN_FORMAT = "grasplens-run"
RUN_FORMAT_VERSION = 1
#: The largest run.json read (one a run writes is a few kB: configuration, plan, file hashes).
MAX_RUN_FILE_BYTES = 16 * 1024**2
TRIALS_DIR = "trials"
#: The write lock of an output folder (see :mod:`grasplens.database.lock`); hidden from pyarrow.
LOCK_FILE = ".lock"
#: What a run's start writes before its run.json (:func:`grasplens.database.open_run`): the
#: empty ledger (``ledger.LEDGER_FILE``) and the empty folder of its rows (``trials``, or a
#: sweep's ``samples``). Found empty in a folder without run.json, they are what a start killed
#: or failed in between left, no sign of a user's folder, and the next run may use it.
START_LEFTOVERS = ("ledger.jsonl", TRIALS_DIR, "samples")
#: Keyword arguments of ``pyarrow.parquet.write_table`` for every part file: a CRC per page, so a
#: flipped bit is a read error naming the file instead of a silently changed value.
PARQUET_WRITE_OPTIONS: dict[str, Any] = {"write_page_checksum": True}
#: pyarrow.dataset skips files and folders whose names start with these.
HIDDEN_PREFIXES = (".", "_")
#: The keys of run.json's "plan": what a run simulates (its rows are every combination of the
#: objects, gripper, preshapes and contexts with each id of ``hypothesis_ids``, or of
#: ``range(hypotheses)`` when that is null).
PLAN_KEYS: dict[str, str] = {
    "objects": "a list of object names",
    "gripper": "a gripper name",
    "preshapes": "a list of preshape names",
    "contexts": "a list of context names",
    "hypotheses": "a non-negative integer",
    "hypothesis_ids": "null or a list of integers",
}
# Hive's name for a null partition; a real value spelled so would read back as null.
_HIVE_NULL = "__HIVE_DEFAULT_PARTITION__"
_MAX_NAME_BYTES = 255


def _segment(column: str, value: str) -> str:
    if not isinstance(value, str) or not value or value == _HIVE_NULL:
        why = " (hive's marker of a missing value: it would read back as null)"
        raise DatabaseError(
            f"{column} name {value!r} cannot be a partition value"
            f"{why if value == _HIVE_NULL else ''}; expected a non-empty name, not {_HIVE_NULL}"
        )
    try:
        # safe="" encodes '/', ':', '%', '+' and the rest; pyarrow's uri decoding undoes it.
        segment = f"{column}={quote(value, safe='')}"
    except UnicodeEncodeError as exc:
        raise DatabaseError(
            f"{column} name {value!r} is not valid text ({exc.reason}); expected a name that "
            "encodes as UTF-8"
        ) from exc
    if len(segment.encode()) > _MAX_NAME_BYTES:
        raise DatabaseError(
            f"{column} name {value!r} is too long for a folder name once encoded "
            f"({len(segment.encode())} > {_MAX_NAME_BYTES} bytes); use a shorter name"
        )
    return segment


def partition_dir(out: str | os.PathLike[str], obj: str, gripper: str, context: str) -> Path:
    """The folder under ``out/trials`` that holds the trials of one (object, gripper, context).

    Raises
    ------
    DatabaseError
        A name is empty, is hive's null marker, or is too long for a folder name once encoded.
    """
    values = (obj, gripper, context)
    parts = [_segment(c, v) for c, v in zip(PARTITION_COLUMNS, values, strict=True)]
    return Path(out, TRIALS_DIR, *parts)


def check_partition_names(plan: Mapping[str, Any]) -> None:
    """Refuse a plan whose object, gripper or context names cannot be partition folders (see
    :func:`partition_dir`): called before anything of a run is written, so a run that would fail
    at its first write is refused with nothing on disk.

    Raises
    ------
    DatabaseError
        As :func:`partition_dir`, naming the plan's offending name.
    """
    names = [("object", o) for o in plan.get("objects") or ()]
    names.append(("gripper", plan.get("gripper")))
    names += [("context", c) for c in plan.get("contexts") or ()]
    for column, value in names:
        _segment(column, value)


def part_file_partition(relative: str | os.PathLike[str]) -> tuple[str, str, str] | None:
    """(object, gripper, context) of a part file given by its path under ``trials/``, or None
    when the path is not ``object=<o>/gripper=<g>/context=<c>/<name>.parquet`` with decodable
    values (then it is not a part file grasplens wrote)."""
    parts = Path(relative).parts
    if len(parts) != len(PARTITION_COLUMNS) + 1 or not parts[-1].endswith(".parquet"):
        return None
    values = []
    for column, segment in zip(PARTITION_COLUMNS, parts[:-1], strict=False):
        prefix = f"{column}="
        if not segment.startswith(prefix):
            return None
        try:
            value = unquote(segment[len(prefix) :], errors="strict")
        except UnicodeDecodeError:
            return None
        if not value or value == _HIVE_NULL:
            return None
        values.append(value)
    return values[0], values[1], values[2]


def is_hidden(relative: str | os.PathLike[str]) -> bool:
    """Whether pyarrow.dataset skips this path under ``trials/`` (a part starts with '.' or '_')."""
    return any(part.startswith(HIDDEN_PREFIXES) for part in Path(relative).parts)


def _start_leftover(path: Path) -> bool:
    """Whether ``path`` is one of :data:`START_LEFTOVERS`, still empty."""
    if path.name not in START_LEFTOVERS:
        return False
    try:
        if path.is_dir():
            return not any(path.iterdir())
        return path.is_file() and path.stat().st_size == 0
    except OSError:
        return False


def check_output_folder(out: Path, allow: tuple[str, ...] = (LOCK_FILE,)) -> None:
    """Refuse an ``out`` that is a file, or a non-empty folder (names in ``allow`` aside, and
    what a start that never wrote run.json left: :data:`START_LEFTOVERS`, empty) with no
    ``run.json``: such a folder is not a grasplens output and must not be written into.

    Raises
    ------
    DatabaseError
        As described, with the fix (a new or empty --out folder).
    """
    if out.exists() and not out.is_dir():
        raise DatabaseError(f"output path {str(out)!r} exists and is not a folder")
    if not out.is_dir() or (out / RUN_FILE).exists():
        return
    if any(p.name not in allow and not _start_leftover(p) for p in out.iterdir()):
        raise DatabaseError(
            f"{str(out)!r} is not empty and has no {RUN_FILE}, so it is not a grasplens output "
            "folder; choose a new or empty --out folder"
        )


def check_plan(plan: Any, where: str) -> dict[str, Any]:
    """The plan itself once its keys and types are checked (see :data:`PLAN_KEYS`; other keys
    are kept unchecked).

    Raises
    ------
    DatabaseError
        A key is missing, unknown, or of the wrong type; the message names it and ``where``.
    """
    if not isinstance(plan, Mapping):
        raise DatabaseError(f"{where}: the plan is {type(plan).__name__}; expected an object")
    missing = [k for k in PLAN_KEYS if k not in plan]
    if missing:
        raise DatabaseError(
            f"{where}: the plan lacks {', '.join(map(repr, missing))}; expected the keys "
            f"{', '.join(PLAN_KEYS)} (other keys, such as input hashes, are kept as they are)"
        )

    def strings(value: Any) -> bool:
        return isinstance(value, list) and all(isinstance(v, str) for v in value)

    def integer(value: Any) -> bool:
        return isinstance(value, int) and not isinstance(value, bool)

    ids = plan["hypothesis_ids"]
    valid = {
        "objects": strings(plan["objects"]),
        "gripper": isinstance(plan["gripper"], str),
        "preshapes": strings(plan["preshapes"]),
        "contexts": strings(plan["contexts"]),
        "hypotheses": integer(plan["hypotheses"]) and plan["hypotheses"] >= 0,
        "hypothesis_ids": ids is None or (isinstance(ids, list) and all(map(integer, ids))),
    }
    for key, ok in valid.items():
        if not ok:
            raise DatabaseError(
                f"{where}: plan key {key!r} is {plan[key]!r}; expected {PLAN_KEYS[key]}"
            )
    return dict(plan)


def run_plan(doc: Mapping[str, Any], path: Path) -> dict[str, Any] | None:
    """The checked plan of a parsed run.json ``doc`` read from ``path``; None if it has none."""
    if doc.get("plan") is None:
        return None
    return check_plan(doc["plan"], f"{str(path)!r}")


def read_run_file(path: Path) -> dict[str, Any]:
    """The parsed ``run.json`` document at ``path`` (format, config, versions, created); one
    larger than :data:`MAX_RUN_FILE_BYTES` is refused unread."""
    size = size_beyond(path, MAX_RUN_FILE_BYTES)
    if size is not None:
        raise DatabaseError(
            f"run configuration {str(path)!r} is {size:,} bytes; expected at most "
            f"{MAX_RUN_FILE_BYTES:,} (MAX_RUN_FILE_BYTES): a run.json grasplens writes is a few kB"
        )
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise DatabaseError(f"cannot read run configuration {str(path)!r}: {exc}") from exc
    except RecursionError as exc:  # arrays or objects nested thousands deep
        raise DatabaseError(
            f"cannot read run configuration {str(path)!r}: it is nested too deeply; expected "
            "the JSON object a grasplens run writes"
        ) from exc
    if not isinstance(doc, dict) or doc.get("format") != RUN_FORMAT or "config" not in doc:
        raise DatabaseError(
            f"{str(path)!r} is not a grasplens run.json (expected an object with "
            f"format={RUN_FORMAT!r} and a 'config' entry)"
        )
    if not isinstance(doc["config"], dict):
        raise DatabaseError(
            f"{str(path)!r}: 'config' is {_short(doc['config'])}; expected an object (the run's "
            "configuration)"
        )
    return doc


def _short(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def data_folder(out: str | os.PathLike[str], data_dir: str = TRIALS_DIR) -> Path:
    """``out/data_dir`` (missing in a run that has written nothing yet).

    Raises
    ------
    DatabaseError
        It exists but is not a folder.
    """
    folder = Path(out, data_dir)
    if folder.exists() and not folder.is_dir():
        raise DatabaseError(
            f"{str(folder)!r} is not a folder; expected the folder of the run's part files "
            f"(move the file away; a resume then simulates the run's trials)"
        )
    return folder


def trials_dataset(out: str | os.PathLike[str], schema: pa.Schema = TRIAL_SCHEMA) -> ds.Dataset:
    """The trials dataset of ``out`` with partition columns as plain strings."""
    import pyarrow.dataset as ds

    partitioning = ds.partitioning(
        pa.schema([TRIAL_SCHEMA.field(c) for c in PARTITION_COLUMNS]), flavor="hive"
    )
    trials = data_folder(out, TRIALS_DIR)
    if not trials.is_dir():
        return ds.dataset(pa.Table.from_batches([], schema=schema))
    # Page checksums are verified on every scan of this dataset.
    parquet = ds.ParquetFileFormat(
        default_fragment_scan_options=ds.ParquetFragmentScanOptions(page_checksum_verification=True)
    )
    try:
        return ds.dataset(trials, schema=schema, format=parquet, partitioning=partitioning)
    except (OSError, pa.ArrowException) as exc:
        raise DatabaseError(
            f"cannot open trials dataset {str(trials)!r}: {exc}; expected only the folders "
            "grasplens writes there (object=<name>/gripper=<name>/context=<name>)"
        ) from exc

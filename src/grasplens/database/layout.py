"""Where things live in an output folder: ``run.json``, ``trials/`` and its partition folders.

Shared by the writer and the reader so both agree on names and encodings. ``trials/`` is a hive
dataset ``object=<o>/gripper=<g>/context=<c>/``; values are URI-encoded (``table:0`` is stored
as ``context=table%3A0``), which pyarrow's default ``segment_encoding="uri"`` decodes back.
Plain ``ds.dataset(OUT / "trials", partitioning="hive")`` infers partition types, so a name such
as ``"12"`` reads back as an integer there; :func:`trials_dataset` declares them strings.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any
from urllib.parse import quote

import pyarrow as pa
import pyarrow.dataset as ds

from grasplens.database.schema import PARTITION_COLUMNS, TRIAL_SCHEMA
from grasplens.errors import DatabaseError

__all__ = [
    "RUN_FILE",
    "RUN_FORMAT",
    "RUN_FORMAT_VERSION",
    "TEMP_PREFIX",
    "TRIALS_DIR",
    "partition_dir",
    "read_run_file",
    "trials_dataset",
]

RUN_FILE = "run.json"
RUN_FORMAT = "grasplens-run"
RUN_FORMAT_VERSION = 1
TRIALS_DIR = "trials"
#: Temp files start with '.', which pyarrow.dataset ignores, so a half-written file is invisible.
TEMP_PREFIX = ".tmp-"
# Hive's name for a null partition; a real value spelled so would read back as null.
_HIVE_NULL = "__HIVE_DEFAULT_PARTITION__"
_MAX_NAME_BYTES = 255


def _segment(column: str, value: str) -> str:
    if not value or value == _HIVE_NULL:
        raise DatabaseError(
            f"{column} name {value!r} cannot be a partition value; expected a non-empty name"
        )
    # safe="" encodes '/', ':', '%', '+' and the rest; pyarrow's uri segment decoding undoes it.
    segment = f"{column}={quote(value, safe='')}"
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


def read_run_file(path: Path) -> dict[str, Any]:
    """The parsed ``run.json`` document at ``path`` (format, config, versions, created)."""
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise DatabaseError(f"cannot read run configuration {str(path)!r}: {exc}") from exc
    if not isinstance(doc, dict) or doc.get("format") != RUN_FORMAT or "config" not in doc:
        raise DatabaseError(
            f"{str(path)!r} is not a grasplens run.json (expected an object with "
            f"format={RUN_FORMAT!r} and a 'config' entry)"
        )
    return doc


def trials_dataset(out: str | os.PathLike[str], schema: pa.Schema = TRIAL_SCHEMA) -> ds.Dataset:
    """The trials dataset of ``out`` with partition columns as plain strings."""
    partitioning = ds.partitioning(
        pa.schema([TRIAL_SCHEMA.field(c) for c in PARTITION_COLUMNS]), flavor="hive"
    )
    trials = Path(out, TRIALS_DIR)
    if not trials.is_dir():
        return ds.dataset(pa.Table.from_batches([], schema=schema))
    try:
        return ds.dataset(trials, schema=schema, format="parquet", partitioning=partitioning)
    except (OSError, pa.ArrowException) as exc:
        raise DatabaseError(
            f"cannot open trials dataset {str(trials)!r}: {exc}; expected only the folders "
            "grasplens writes there (object=<name>/gripper=<name>/context=<name>)"
        ) from exc

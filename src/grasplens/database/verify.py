"""Checking a grasp database against itself and its plan: what ``grasplens db verify`` reports.

A database can hold rows it should not: a trial stored twice (two writers at once, a copied part
file, another seed's part), rows outside the run's plan (a backup folder such as
``trials/object=mug.bak/``, a part of another run), too few rows (a run stopped early), a file
whose bytes changed, or a file in ``trials/`` that is not a part file. :func:`verify` finds all
of these, names the files that hold them, and counts the part files per partition. The readers
(:mod:`grasplens.database.reader`) run the cheap part of it, on the key columns they read
anyway, before they return anything. This module reads the part files (footers, key
columns, page checksums) and puts the findings together; it never changes a database. The
key-column checks are :mod:`grasplens.database.key_checks`, the report and its text
:mod:`grasplens.database.verify_report`.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from grasplens.database.key_checks import KeyFindings, check_keys
from grasplens.database.layout import (
    RUN_FILE,
    TRIALS_DIR,
    is_hidden,
    part_file_partition,
    read_run_file,
    run_plan,
)
from grasplens.database.lock import writer_of
from grasplens.database.schema import (
    KEY_COLUMNS,
    PARTITION_COLUMNS,
    REQUIRED_COLUMNS,
    TRIAL_SCHEMA,
)
from grasplens.database.sweep import refuse_sweep_folder
from grasplens.database.verify_report import (
    MAX_EXAMPLES,
    PartitionFiles,
    VerifyReport,
    incomplete_text,
    resume_command,
)
from grasplens.errors import DatabaseError

# KeyFindings, check_keys, MAX_EXAMPLES, PartitionFiles, VerifyReport, incomplete_text and
# resume_command live in key_checks / verify_report; they stay importable from here.
__all__ = [
    "MAX_EXAMPLES",
    "KeyFindings",
    "PartitionFiles",
    "VerifyReport",
    "check_keys",
    "incomplete_text",
    "resume_command",
    "verify",
    "verify_folder",
]

_DATA_SCHEMA = pa.schema([f for f in TRIAL_SCHEMA if f.name not in PARTITION_COLUMNS])


# ---------------------------------------------------------------------------------- whole files
def _schema_problem(schema: pa.Schema) -> str | None:
    """Why a part file's columns are not those grasplens writes, or None."""
    unknown = [n for n in schema.names if n not in _DATA_SCHEMA.names]
    if unknown:
        return f"unknown column(s) {unknown}; expected columns of TRIAL_SCHEMA"
    for f in schema:
        expected = _DATA_SCHEMA.field(f.name).type
        if not f.type.equals(expected):
            return f"column {f.name!r} is {f.type}, expected {expected}"
    lacking = [n for n in REQUIRED_COLUMNS if n not in schema.names and n in _DATA_SCHEMA.names]
    if lacking:
        return f"lacks required column(s) {lacking}"
    return None


@dataclass
class _Scan:
    parts: list[str] = field(default_factory=list)  # relative to out
    keys: list[pa.Table] = field(default_factory=list)
    corrupt: list[tuple[str, str]] = field(default_factory=list)
    stray: list[str] = field(default_factory=list)
    hidden: list[str] = field(default_factory=list)
    partitions: dict[tuple[str, str, str], list[int]] = field(default_factory=dict)


def _scan(out: Path, full: bool) -> _Scan:
    """Every file under ``out/trials``: part files opened (read whole when ``full``, with page
    checksums), their key columns gathered with the file index; the rest classified."""
    scan = _Scan()
    trials = out / TRIALS_DIR
    for dirpath, dirnames, filenames in os.walk(trials):
        dirnames.sort()
        for name in sorted(filenames):
            path = Path(dirpath, name)
            relative = path.relative_to(trials)
            shown = str(Path(TRIALS_DIR, relative))
            if is_hidden(relative):
                scan.hidden.append(shown)
                continue
            partition = part_file_partition(relative)
            if partition is None:
                scan.stray.append(shown)
                continue
            stats = scan.partitions.setdefault(partition, [0, 0, 0])
            stats[0] += 1
            try:
                stats[2] += path.stat().st_size
                reader = pq.ParquetFile(path, page_checksum_verification=True)
                problem = _schema_problem(reader.schema_arrow)
                if problem is not None:
                    scan.corrupt.append((shown, problem))
                    continue
                columns = None if full else ["preshape", "hypothesis_id"]
                table = reader.read(columns=columns)
            except (OSError, pa.ArrowException, ValueError) as exc:
                scan.corrupt.append((shown, " ".join(str(exc).split())))
                continue
            stats[1] += table.num_rows
            index = len(scan.parts)
            scan.parts.append(shown)
            n = table.num_rows
            scan.keys.append(
                pa.table(
                    {
                        "object": pa.array([partition[0]] * n, pa.string()),
                        "gripper": pa.array([partition[1]] * n, pa.string()),
                        "preshape": table.column("preshape"),
                        "context": pa.array([partition[2]] * n, pa.string()),
                        "hypothesis_id": table.column("hypothesis_id"),
                        "file": pa.array(np.full(n, index, dtype=np.int32)),
                    }
                )
            )
    return scan


def _key_table(scan: _Scan) -> pa.Table:
    schema = pa.schema(
        [*(TRIAL_SCHEMA.field(c).remove_metadata() for c in KEY_COLUMNS), ("file", pa.int32())]
    )
    tables = [t.cast(schema) for t in scan.keys]
    return pa.concat_tables(tables) if tables else schema.empty_table()


def _files_of(table: pa.Table, positions: np.ndarray, parts: list[str]) -> tuple[str, ...]:
    if not len(positions):
        return ()
    index = table.column("file").to_numpy()[positions]
    return tuple(parts[i] for i in np.unique(index))


def verify_folder(out: Path, doc: Mapping[str, Any], *, full: bool) -> VerifyReport:
    """:func:`verify` of an output folder whose run.json ``doc`` is already read.

    full : read every part file whole (page checksums of every column); else only footers and
        the key columns (what the readers do, to name the files of a problem they found).
    """
    plan = run_plan(doc, out / RUN_FILE)
    scan = _scan(out, full)
    keys = _key_table(scan)
    found = check_keys(keys, plan)
    writer = writer_of(out)
    return VerifyReport(
        out=str(out),
        plan_recorded=plan is not None,
        planned=found.planned,
        stored_rows=found.rows,
        complete_rows=found.complete_rows,
        duplicate_rows=found.duplicate_rows,
        duplicate_keys=found.duplicate_keys,
        duplicate_examples=found.duplicate_examples,
        duplicate_files=_files_of(keys, found.duplicate_positions, scan.parts),
        outside_rows=found.outside_rows,
        outside_examples=found.outside_examples,
        outside_files=_files_of(keys, found.outside_positions, scan.parts),
        missing_examples=found.missing_examples,
        corrupt_files=tuple(scan.corrupt),
        stray_files=tuple(scan.stray),
        hidden_files=tuple(scan.hidden),
        partitions=tuple(
            PartitionFiles(o, g, c, files, rows, size)
            for (o, g, c), (files, rows, size) in sorted(scan.partitions.items())
        ),
        writer=None if writer is None else writer.describe(),
        checked="full" if full else "keys",
        command=resume_command(doc["config"]),
    )


def verify(out: str | os.PathLike[str]) -> VerifyReport:
    """Check every part file of a database and every row's key against the run's plan.

    Reads each part file whole with Parquet page checksums verified and its schema checked;
    finds (object, gripper, preshape, context, hypothesis_id) keys stored more than once, rows
    outside the plan recorded in ``run.json`` and how many planned rows are missing, with the
    files that hold each problem; lists files in ``trials/`` that are not part files. Without a
    recorded plan (run.json of an older version), only duplicates and file integrity are checked.

    Raises
    ------
    DatabaseError
        ``out`` is missing, has no readable ``run.json``, or its plan is malformed.
    """
    out = Path(out)
    run_file = out / RUN_FILE
    if not out.is_dir() or not run_file.is_file():
        raise DatabaseError(
            f"no grasp database at {str(out)!r}: expected a folder with {RUN_FILE} (the --out "
            "folder of a grasplens run)"
        )
    doc = read_run_file(run_file)
    refuse_sweep_folder(out, doc)
    return verify_folder(out, doc, full=True)

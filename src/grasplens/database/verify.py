"""Checking a grasp database against itself and its plan: what ``grasplens db verify`` reports.

A database can hold rows it should not: a trial stored twice (two writers at once, a copied part
file), rows outside the run's plan (a backup folder such as ``trials/object=mug.bak/``), a part
of another run (another seed's, put in place of this run's), too few rows (a run stopped early),
a committed part that is gone or whose bytes changed (its sha256 is not the ledger's), or a file
in ``trials/`` that is not a part file. :func:`verify` finds all of these, names the files that
hold them, counts the part files per partition, and sums it up in one status (complete,
unfinished, lost, foreign, damaged: :data:`~grasplens.database.verify_report.EXIT_CODES`). The
readers (:mod:`grasplens.database.reader`) run the cheap part of it, on the ledger, the
footers and the key columns they read anyway, before they return anything. This module reads
the part files (footers, key columns, page checksums, sha256) and puts the findings together;
it never changes a database. The key-column checks are :mod:`grasplens.database.key_checks`,
the ledger :mod:`grasplens.database.ledger`, the report and its text
:mod:`grasplens.database.verify_report`.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Mapping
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
    data_folder,
    is_hidden,
    part_file_partition,
    read_run_file,
    run_plan,
)
from grasplens.database.ledger import (
    Entry,
    Ledger,
    doc_run_id,
    file_sha256,
    part_run_id,
    read_ledger,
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
    EXIT_CODES,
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
    "EXIT_CODES",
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
    lost: list[tuple[str, str]] = field(default_factory=list)
    foreign: list[tuple[str, str]] = field(default_factory=list)
    unledgered: list[str] = field(default_factory=list)


def _committed_problem(path: Path, committed: Entry, full: bool) -> str | None:
    """Why a ledgered part file is not what was committed (size, or with ``full`` its sha256),
    or None."""
    size = path.stat().st_size
    if size != committed.bytes:
        return f"changed since it was committed ({committed.bytes:,} bytes then, {size:,} now)"
    if full:
        digest = file_sha256(path)
        if digest != committed.sha256:
            return (
                f"changed since it was committed (sha256 {committed.sha256[:12]}... then, "
                f"{digest[:12]}... now)"
            )
    return None


def _owner_problem(schema: pa.Schema, run_id: str) -> str | None:
    """Why a part file the ledger lacks is not this run's (its identity), or None."""
    owner = part_run_id(schema)
    if owner == run_id:
        return None
    if owner is None:
        return f"it carries no run identity (this run is {run_id})"
    return f"written by run {owner}, not this run ({run_id})"


def _files(trials: Path) -> list[Path]:
    """Every file under ``trials``, folders and names in sorted order."""
    found = []
    for dirpath, dirnames, filenames in os.walk(trials):
        dirnames.sort()
        found += [Path(dirpath, name) for name in sorted(filenames)]
    return found


def _scan(
    out: Path,
    full: bool,
    run_id: str | None = None,
    ledger: Ledger | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> _Scan:
    """Every file under ``out/trials``: part files opened (read whole when ``full``, with page
    checksums; a ledgered one checked against its entry first, an unledgered one's identity
    against ``run_id``), their key columns gathered with the file index; the rest classified.
    Lost and foreign parts' rows are counted nowhere. ``progress(files done, files)``."""
    scan = _Scan()
    trials = out / TRIALS_DIR
    entries = ledger.entries if ledger is not None and ledger.state == "ok" else None
    seen: set[str] = set()
    paths = _files(trials)
    for done, path in enumerate(paths, start=1):
        relative = path.relative_to(trials)
        shown = Path(TRIALS_DIR, relative).as_posix()
        partition = part_file_partition(relative)
        if is_hidden(relative):
            scan.hidden.append(shown)
        elif partition is None:
            scan.stray.append(shown)
        else:
            seen.add(shown)
            committed = None if entries is None else entries.get(shown)
            _scan_part(scan, path, shown, partition, full, run_id, committed, entries is not None)
        if progress is not None:
            progress(done, len(paths))
    for part, committed in sorted((entries or {}).items()):
        if part.startswith(f"{TRIALS_DIR}/") and part not in seen:
            scan.lost.append((part, f"missing (committed with {committed.rows:,} rows)"))
    return scan


def _scan_part(
    scan: _Scan,
    path: Path,
    shown: str,
    partition: tuple[str, str, str],
    full: bool,
    run_id: str | None,
    committed: Entry | None,
    ledgered: bool,
) -> None:
    """One part file of :func:`_scan`, added to ``scan`` where it belongs."""
    stats = scan.partitions.setdefault(partition, [0, 0, 0])
    stats[0] += 1
    try:
        stats[2] += path.stat().st_size
        if committed is not None:
            changed = _committed_problem(path, committed, full)
            if changed is not None:
                scan.lost.append((shown, changed))
                return
        reader = pq.ParquetFile(path, page_checksum_verification=True)
        if run_id is not None and committed is None:  # whose, before what it holds
            problem = _owner_problem(reader.schema_arrow, run_id)
            if problem is not None:
                scan.foreign.append((shown, problem))
                return
            if ledgered:
                scan.unledgered.append(shown)
        problem = _schema_problem(reader.schema_arrow)
        if problem is not None:
            scan.corrupt.append((shown, problem))
            return
        columns = None if full else ["preshape", "hypothesis_id"]
        table = reader.read(columns=columns)
    except (OSError, pa.ArrowException, ValueError) as exc:
        scan.corrupt.append((shown, " ".join(str(exc).split())))
        return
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


def verify_folder(
    out: Path,
    doc: Mapping[str, Any],
    *,
    full: bool,
    progress: Callable[[int, int], None] | None = None,
) -> VerifyReport:
    """:func:`verify` of an output folder whose run.json ``doc`` is already read.

    full : read every part file whole (page checksums of every column, sha256 of every
        committed file); else only footers, the key columns and the committed files' sizes
        (what the readers do, to name the files of a problem they found).
    progress : called as progress(files checked, files) after each file.
    """
    plan = run_plan(doc, out / RUN_FILE)
    data_folder(out, TRIALS_DIR)
    run_id = doc_run_id(doc, out / RUN_FILE)
    ledger = read_ledger(out, run_id)
    scan = _scan(out, full, run_id, ledger, progress)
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
        run_id=run_id,
        ledger=ledger.state,
        ledger_problem=ledger.problem,
        committed_files=len(ledger.entries),
        lost_files=tuple(scan.lost),
        foreign_files=tuple(scan.foreign),
        unledgered_files=tuple(scan.unledgered),
    )


def verify(
    out: str | os.PathLike[str], *, progress: Callable[[int, int], None] | None = None
) -> VerifyReport:
    """Check every part file of a database and every row's key against the run's plan.

    Checks each part file against the run's ledger (a committed file missing, or its sha256
    changed: lost; a file the ledger lacks that carries another run's identity or none:
    foreign); reads each part file whole with Parquet page checksums verified and its schema
    checked; finds (object, gripper, preshape, context, hypothesis_id) keys stored more than
    once, rows outside the plan recorded in ``run.json`` and how many planned rows are missing,
    with the files that hold each problem; lists files in ``trials/`` that are not part files.
    The report's ``status`` sums it up. Without a recorded plan (run.json of an older version),
    completeness is not checked; without a run identity (older still), neither are lost nor
    foreign parts. ``progress(files checked, files)`` is called after each file.

    Raises
    ------
    DatabaseError
        ``out`` is missing, has no readable ``run.json``, or its plan is malformed.
    """
    if not os.fspath(out):
        raise DatabaseError("no grasp database at '': the folder name is empty")
    out = Path(out)
    run_file = out / RUN_FILE
    if not out.is_dir() or not run_file.is_file():
        raise DatabaseError(
            f"no grasp database at {str(out)!r}: expected a folder with {RUN_FILE} (the --out "
            "folder of a grasplens run)"
        )
    doc = read_run_file(run_file)
    refuse_sweep_folder(out, doc)
    return verify_folder(out, doc, full=True, progress=progress)

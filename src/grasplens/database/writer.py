"""Writing a run's grasp database: ``run.json`` once, then Parquet files as batches of trials end.

An output folder ``OUT`` holds ``OUT/run.json`` (the run's configuration, its plan, versions,
creation time) and ``OUT/trials/``, a hive-partitioned Parquet dataset
(``object=<o>/gripper=<g>/context=<c>/part-<first_id>-<uuid8>.parquet``, values URI-encoded).
Every file appears atomically (hidden temp file, fsync, ``os.replace``), so a process killed at
any moment leaves a dataset that opens and holds only whole files; a batch spanning several
partitions is whole per partition, and a resumed run re-simulates exactly the ids not stored.
Every file has Parquet page checksums and carries the run's identity (``run.json``'s
``run_id``) in its metadata, and each one is recorded in ``OUT/ledger.jsonl`` (path, rows,
bytes, sha256) once it has landed (:mod:`grasplens.database.ledger`), so that a part lost or
replaced later is noticed. One writer per folder at a time: the caller holds
:func:`grasplens.database.lock_run` for the whole run, and every commit first checks that the
folder is still the one locked; :func:`open_run` deletes what a killed writer left half-written
and settles the ledger (:mod:`grasplens.database.resume`) only when no other live process holds
that lock. Reading is :mod:`grasplens.database.reader`.
"""

from __future__ import annotations

import datetime as _dt
import functools
import hashlib
import json
import os
import uuid
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc
import pyarrow.parquet as pq

from grasplens._files import atomic_writer, write_atomic
from grasplens.database import arrow
from grasplens.database.layout import (
    LOCK_FILE,
    PARQUET_WRITE_OPTIONS,
    RUN_FILE,
    RUN_FORMAT,
    RUN_FORMAT_VERSION,
    TEMP_PREFIX,
    TRIALS_DIR,
    check_output_folder,
    check_partition_names,
    check_plan,
    partition_dir,
    read_run_file,
    run_plan,
    trials_dataset,
)
from grasplens.database.ledger import (
    append_entries,
    doc_run_id,
    new_ledger,
    new_run_id,
    run_id_of,
    with_run_id,
)
from grasplens.database.lock import FolderBusyError, check_writer, holds_lock, lock_run
from grasplens.database.resume import settle
from grasplens.database.schema import PARTITION_COLUMNS, TRIAL_SCHEMA, conform_table, rows_to_table
from grasplens.errors import DatabaseError

__all__ = ["RunInfo", "open_run", "stored_ids", "write_batch", "write_part_file"]


@dataclass(frozen=True)
class RunInfo:
    """What :func:`open_run` found or created.

    ``resumed`` is true when ``run.json`` already existed with the same configuration;
    ``plan`` is the run's plan as stored (None for a run.json written without one);
    ``run_id`` the run's identity (None for a run.json written before identities).
    """

    out: Path
    config: dict[str, Any]
    versions: dict[str, str | None] = field(default_factory=dict)
    created: str = ""
    resumed: bool = False
    plan: dict[str, Any] | None = None
    run_id: str | None = None


@functools.cache
def _versions() -> dict[str, str | None]:
    """Versions recorded in run.json (read once per process: reading package metadata is slow)."""

    def get(name: str) -> str | None:
        try:
            return version(name)
        except PackageNotFoundError:
            return None

    return {"grasplens": get("grasplens"), "mujoco": get("mujoco"), "pyarrow": pa.__version__}


def _normalise(config: Mapping[str, Any], what: str = "run configuration") -> dict[str, Any]:
    """The config as it reads back from JSON (tuples become lists), for a faithful comparison."""
    try:
        return json.loads(json.dumps(dict(config), sort_keys=True, allow_nan=True))
    except (TypeError, ValueError) as exc:
        raise DatabaseError(f"{what} is not JSON-serialisable: {exc}") from exc


def _diff(old: Any, new: Any, prefix: str = "") -> list[str]:
    """Dotted key paths where two JSON values differ, as ``'key': old (stored) != new (new)``."""
    if isinstance(old, dict) and isinstance(new, dict):
        lines = []
        for key in sorted(set(old) | set(new), key=str):
            path = f"{prefix}.{key}" if prefix else str(key)
            if key not in old:
                lines.append(f"{path!r}: absent (stored) != {new[key]!r} (new)")
            elif key not in new:
                lines.append(f"{path!r}: {old[key]!r} (stored) != absent (new)")
            else:
                lines.extend(_diff(old[key], new[key], path))
        return lines
    if old != new:
        return [f"{prefix or '<config>'!r}: {old!r} (stored) != {new!r} (new)"]
    return []


def _remove_temp_files(trials: Path) -> None:
    """Delete what a killed writer left half-written; only ever called under the folder's lock."""
    for dirpath, _dirnames, filenames in os.walk(trials):
        for name in filenames:
            if name.startswith(TEMP_PREFIX):
                try:
                    os.remove(os.path.join(dirpath, name))
                except FileNotFoundError:
                    pass


def _tidy(out: Path, doc: Mapping[str, Any], data_dir: str) -> None:
    """Remove leftover temp files and settle the ledger, but only under the lock: the temp
    files and unledgered parts of a live writer are its own."""
    if holds_lock(out):
        _remove_temp_files(out / data_dir)
        settle(out, doc, data_dir)
        return
    try:
        with lock_run(out):  # for the tidying only; the caller did not lock the run
            _remove_temp_files(out / data_dir)
            settle(out, doc, data_dir)
    except FolderBusyError:
        pass  # another live process writes this folder: what it left is not a leftover


def _run_doc_bytes(doc: Mapping[str, Any]) -> bytes:
    return (json.dumps(doc, indent=2, sort_keys=True) + "\n").encode()


def open_run(
    out: str | os.PathLike[str],
    config: Mapping[str, Any],
    *,
    plan: Mapping[str, Any] | None = None,
    backend: str | None = None,
    data_dir: str = TRIALS_DIR,
) -> RunInfo:
    """Create the output folder of a run, or check that an existing one has the same config.

    Call it inside :func:`grasplens.database.lock_run` for the same folder, so that no other
    process writes it meanwhile.

    Parameters
    ----------
    out
        The output folder; created if missing. An existing empty folder is used as is.
    config
        The run configuration, a JSON-serialisable mapping. Versions and creation time are
        recorded beside it in ``run.json`` but never compared.
    plan
        What the run simulates (keys :data:`~grasplens.database.layout.PLAN_KEYS`), stored as
        run.json's ``"plan"``, which :func:`grasplens.database.verify` checks the rows against.
        On resume it is compared key by key like ``config``; a run.json without a plan (written
        by an older version) gets this one recorded. None: no plan is stored or compared.
    backend
        The backend that runs the trials now ("local", "ray", ...): run.json's ``"backends"``
        lists every backend that wrote the folder, in the order first used. Never compared (the
        CPU backends give the same rows).
    data_dir
        The folder under ``out`` the rows go to (created; its leftover temp files are removed
        on resume): ``trials`` for a grasp database, ``samples`` for a parameter sweep.

    Raises
    ------
    DatabaseError
        ``out`` is a file, or a non-empty folder without ``run.json``; its ``run.json`` is
        unreadable; the plan lacks a key or has a wrong type, or names an object, gripper or
        context that cannot be a partition folder (refused before anything is written); the
        folder was written with a different configuration or plan (the message lists the
        differing keys with the stored and the new value); or, on resume, a part file is not
        this run's, a committed one changed, or the ledger is damaged
        (:func:`grasplens.database.resume.settle`).

    Warns
    -----
    GraspLensWarning
        On resume, committed part files are missing: their trials are simulated again.
    """
    out = Path(out)
    new_config = _normalise(config)
    new_plan = None if plan is None else check_plan(_normalise(plan, "run plan"), "open_run")
    if new_plan is not None:
        check_partition_names(new_plan)
    run_file = out / RUN_FILE
    check_output_folder(out, allow=(LOCK_FILE,))
    if run_file.exists():
        doc = read_run_file(run_file)
        differences = _diff(doc["config"], new_config)
        if differences:
            raise DatabaseError(
                f"{str(out)!r} holds a run with a different configuration; differing keys: "
                + "; ".join(differences)
                + ". Resume only with the same configuration, or choose a new --out folder."
            )
        stored_plan = run_plan(doc, run_file)
        if new_plan is not None and stored_plan is not None:
            differences = _diff(stored_plan, new_plan, "plan")
            if differences:
                raise DatabaseError(
                    f"{str(out)!r} holds a run with a different plan; differing keys: "
                    + "; ".join(differences)
                    + ". Resume only with the same objects, gripper, preshapes, contexts and "
                    "hypotheses, or choose a new --out folder."
                )
        try:
            updated = dict(doc)
            if new_plan is not None and stored_plan is None:  # an older run.json: record it
                updated["plan"] = stored_plan = new_plan
            backends = list(doc.get("backends") or [])
            if backend is not None and backend not in backends:
                updated["backends"] = [*backends, backend]
            if updated != doc:
                write_atomic(run_file, _run_doc_bytes(updated))
            (out / data_dir).mkdir(exist_ok=True)
        except OSError as exc:
            raise DatabaseError(f"cannot update output folder {str(out)!r}: {exc}") from exc
        _tidy(out, doc, data_dir)
        return RunInfo(
            out=out,
            config=doc["config"],
            versions=doc.get("versions", {}),
            created=doc.get("created", ""),
            resumed=True,
            plan=stored_plan,
            run_id=doc_run_id(doc, run_file),
        )
    try:
        out.mkdir(parents=True, exist_ok=True)
        (out / data_dir).mkdir(exist_ok=True)
        versions = dict(_versions())
        created = _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds")
        run_id = new_run_id()
        doc = {
            "format": RUN_FORMAT,
            "format_version": RUN_FORMAT_VERSION,
            "run_id": run_id,
            "config": new_config,
            "versions": versions,
            "created": created,
        }
        if new_plan is not None:
            doc["plan"] = new_plan
        if backend is not None:
            doc["backends"] = [backend]
        new_ledger(out)  # before run.json: a run with an identity always has its ledger
        # run.json last: a folder with it is a complete, resumable output.
        write_atomic(run_file, _run_doc_bytes(doc))
    except OSError as exc:
        raise DatabaseError(f"cannot create output folder {str(out)!r}: {exc}") from exc
    return RunInfo(
        out=out,
        config=new_config,
        versions=versions,
        created=created,
        resumed=False,
        plan=new_plan,
        run_id=run_id,
    )


def _check_run(out: Path) -> None:
    if not (out / RUN_FILE).is_file():
        raise DatabaseError(
            f"{str(out)!r} has no {RUN_FILE}; call open_run(out, config) before write_batch"
        )


def write_batch(
    out: str | os.PathLike[str], batch: pa.Table | Sequence[Mapping[str, Any]]
) -> list[Path]:
    """Append a batch of trials: one Parquet file per (object, gripper, context) in the batch,
    then their ledger lines in one append (one fsync for the batch).

    Parameters
    ----------
    out
        An output folder prepared by :func:`open_run`.
    batch
        A table (checked and cast to :data:`TRIAL_SCHEMA`) or a list of row dicts.

    Returns
    -------
    The paths of the files written, one per partition touched (empty for an empty batch).

    Raises
    ------
    DatabaseError
        ``out`` has no ``run.json``, the batch fails validation, or a file cannot be written.
    """
    out = Path(out)
    _check_run(out)
    table = conform_table(batch) if isinstance(batch, pa.Table) else rows_to_table(batch)
    if table.num_rows == 0:
        return []
    check_writer(out)
    # The rows of each (object, gripper, context), in table order. Grouped here rather than by
    # Table.group_by, which loads pyarrow.dataset and with it pandas.
    groups: dict[tuple[str, str, str], list[int]] = {}
    columns = [table.column(c).to_pylist() for c in PARTITION_COLUMNS]
    for row, key in enumerate(zip(*columns, strict=True)):
        groups.setdefault(key, []).append(row)
    data_columns = [n for n in TRIAL_SCHEMA.names if n not in PARTITION_COLUMNS]
    run_id = run_id_of(out)  # once per batch, not per part
    written: list[Path] = []
    entries: list[dict[str, Any]] = []
    try:
        for (obj, gripper, context), rows in groups.items():
            part = table.take(arrow.numbers(np.array(rows), pa.int64())).select(data_columns)
            directory = partition_dir(out, obj, gripper, context)
            first_id = pc.min(part.column("hypothesis_id")).as_py()
            final, entry = _commit_part(out, directory, part, first_id, "trials", run_id)
            written.append(final)
            if entry is not None:
                entries.append(entry)
    finally:  # the parts that landed, also when a later one failed: one append for the batch
        if run_id is not None:
            append_entries(out, entries, run_id)
    return written


def write_part_file(
    out: str | os.PathLike[str], directory: Path, table: pa.Table, first_id: int, what: str
) -> Path:
    """Commit ``table`` as a new part file ``part-<first_id>-<uuid8>.parquet`` in ``directory``
    (under ``out``; created): with the run's identity in its metadata and page checksums,
    atomically, then recorded in the run's ledger; its path. ``what`` names the rows in the
    error ("trials", "samples"). A run without identity (an older run.json) gets neither.

    Raises
    ------
    DatabaseError
        The folder, the file or the ledger cannot be written (the message names the file).
    """
    run_id = run_id_of(out)
    final, entry = _commit_part(out, directory, table, first_id, what, run_id)
    if run_id is not None and entry is not None:
        append_entries(out, [entry], run_id)
    return final


def _commit_part(
    out: str | os.PathLike[str],
    directory: Path,
    table: pa.Table,
    first_id: int,
    what: str,
    run_id: str | None,
) -> tuple[Path, dict[str, Any] | None]:
    """:func:`write_part_file` up to its ledger line: the part file landed, and its ledger
    entry (None without a run identity), hashed from the very bytes written. The caller appends
    the entry after the rename: a kill in between leaves a part the ledger lacks, which the next
    resume ledgers after checking it (never a ledger line without its file)."""
    final = directory / f"part-{first_id}-{uuid.uuid4().hex[:8]}.parquet"
    try:
        sink = pa.BufferOutputStream()
        pq.write_table(with_run_id(table, run_id), sink, **PARQUET_WRITE_OPTIONS)
        data = sink.getvalue()
        directory.mkdir(parents=True, exist_ok=True)
        with atomic_writer(final, prefix=TEMP_PREFIX) as f:
            f.write(data)
    except (OSError, pa.ArrowException) as exc:
        raise DatabaseError(f"cannot write {what} to {str(final)!r}: {exc}") from exc
    if run_id is None:
        return final, None
    entry = {
        "part": final.relative_to(Path(out)).as_posix(),
        "rows": table.num_rows,
        "bytes": data.size,
        "sha256": hashlib.sha256(data).hexdigest(),
    }
    return final, entry


def stored_ids(
    out: str | os.PathLike[str],
) -> dict[tuple[str, str, str, str], set[int]]:
    """Hypothesis ids already stored, per (object, gripper, preshape, context).

    Reads only the key columns, so it is cheap even for a large database; a resumed run skips
    these ids. Does not verify the database: ids stored twice (by older versions, which did not
    lock) count once, and rows outside the plan are simply never skipped.

    Raises
    ------
    DatabaseError
        ``out`` has no ``run.json`` or a stored file cannot be read.
    """
    out = Path(out)
    _check_run(out)
    if not any((out / TRIALS_DIR).rglob("*.parquet")):  # a new run: nothing to scan (and no
        return {}  # pyarrow.dataset to load, which loads pandas)
    columns = ["object", "gripper", "preshape", "context", "hypothesis_id"]
    try:
        table = trials_dataset(out).to_table(columns=columns)
    except (OSError, pa.ArrowException) as exc:
        raise DatabaseError(f"cannot read stored ids of {str(out)!r}: {exc}") from exc
    result: dict[tuple[str, str, str, str], set[int]] = {}
    grouped = table.group_by(columns[:4]).aggregate([("hypothesis_id", "distinct")])
    for row in grouped.to_pylist():
        key = (row["object"], row["gripper"], row["preshape"], row["context"])
        result[key] = set(row["hypothesis_id_distinct"])
    return result

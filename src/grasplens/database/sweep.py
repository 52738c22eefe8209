"""Storing a parameter sweep (seed 003): ``OUT/run.json`` and ``OUT/samples/part-*.parquet``.

A sweep folder is made like a grasp database (:func:`grasplens.database.open_run` writes
``run.json`` with the configuration and versions; :func:`grasplens.database.lock_run` keeps one
writer at a time) but holds one row per sample in :data:`SWEEP_SCHEMA` under ``samples/``
instead of ``trials/``. Part files appear atomically (hidden temp file, then rename) with page
checksums, so a killed run leaves only whole files and a resume runs exactly the sample ids not
stored. :func:`read_sweep` verifies what it reads against the run's planned ids. Simulating is
:mod:`grasplens.runner.sweep`.
"""

from __future__ import annotations

import os
import warnings
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc

from grasplens.database.layout import RUN_FILE, read_run_file
from grasplens.database.ledger import compare, read_ledger, run_id_of
from grasplens.database.lock import check_writer
from grasplens.database.writer import write_part_file
from grasplens.errors import DatabaseError, IncompleteDatabaseWarning

if TYPE_CHECKING:
    import pandas as pd
    import pyarrow.dataset as ds

__all__ = [
    "SAMPLES_DIR",
    "SWEEP_KIND",
    "refuse_sweep_folder",
    "SWEEP_SCHEMA",
    "read_sweep",
    "stored_sample_ids",
    "sweep_config",
    "write_samples",
]

SAMPLES_DIR = "samples"
#: run.json's ``config["kind"]`` of a sweep folder.
SWEEP_KIND = "parameter_sweep"
#: One row per sample (the issue 13 contract's columns, in its order).
SWEEP_SCHEMA = pa.schema(
    [
        ("x", pa.float64()),
        ("y", pa.float64()),
        ("force", pa.int64()),
        ("angle", pa.float64()),
        ("object_type", pa.int8()),
        ("success", pa.bool_()),
        ("sample_id", pa.int64()),
        ("type_name", pa.string()),
        ("offset_x_m", pa.float64()),
        ("offset_y_m", pa.float64()),
        ("force_value", pa.float64()),
        ("outcome", pa.string()),
        ("reason", pa.string()),
    ]
)
_SHOWN_IDS = 5  # ids a message lists before "..."


def _is_sweep(config: Any) -> bool:
    """Whether a run.json ``config`` is a parameter sweep's."""
    return isinstance(config, dict) and config.get("kind") == SWEEP_KIND


def refuse_sweep_folder(out: str | os.PathLike[str], doc: Mapping[str, Any]) -> None:
    """Raise a DatabaseError saying what ``out`` is when its run.json ``doc`` is a sweep's:
    the grasp-database readers and ``verify`` call it before they look for trials."""
    if _is_sweep(doc.get("config")):
        raise DatabaseError(
            f"{str(out)!r} is a parameter-sweep folder (written by `grasplens sweep`), not a "
            "grasp database; read it with grasplens.database.sweep.read_sweep or train on it "
            f"with `grasplens train-fnn {out}`"
        )


def _ids_text(ids: np.ndarray) -> str:
    shown = ", ".join(str(int(i)) for i in ids[:_SHOWN_IDS])
    return shown + (f", ... ({len(ids)} in all)" if len(ids) > _SHOWN_IDS else "")


def sweep_config(out: str | os.PathLike[str]) -> dict:
    """The configuration ``out/run.json`` records for a sweep.

    Raises
    ------
    DatabaseError
        ``out`` has no readable run.json, or it is not a parameter sweep's.
    """
    path = Path(out, RUN_FILE)
    if not path.is_file():
        raise DatabaseError(
            f"{str(out)!r} has no {RUN_FILE}; expected a folder written by `grasplens sweep`"
        )
    config = read_run_file(path)["config"]
    if not _is_sweep(config):
        raise DatabaseError(
            f"{str(path)!r} is not a parameter sweep's run.json (config kind "
            f"{config.get('kind') if isinstance(config, dict) else None!r}, expected "
            f"{SWEEP_KIND!r}); read a grasp database with grasplens.database.read"
        )
    return config


def write_samples(out: str | os.PathLike[str], table: pa.Table) -> Path | None:
    """Write one batch of sample rows as a new part file; its path (None for no rows).

    Raises
    ------
    DatabaseError
        The table does not have :data:`SWEEP_SCHEMA`'s columns, or the file cannot be written.
    """
    if table.num_rows == 0:
        return None
    try:
        table = table.select(SWEEP_SCHEMA.names).cast(SWEEP_SCHEMA)
    except (KeyError, pa.ArrowException) as exc:
        raise DatabaseError(
            f"sample rows have columns {table.column_names}; expected {SWEEP_SCHEMA.names} ({exc})"
        ) from exc
    first = pc.min(table.column("sample_id")).as_py()
    check_writer(out)
    return write_part_file(out, Path(out, SAMPLES_DIR), table, first, "samples")


def _dataset(out: str | os.PathLike[str]) -> ds.Dataset:
    import pyarrow.dataset as ds  # on use: it loads pandas

    directory = Path(out, SAMPLES_DIR)
    if not directory.is_dir():
        return ds.dataset(pa.Table.from_batches([], schema=SWEEP_SCHEMA))
    parquet = ds.ParquetFileFormat(
        default_fragment_scan_options=ds.ParquetFragmentScanOptions(page_checksum_verification=True)
    )
    try:  # temp files start with '.', which pyarrow.dataset skips
        return ds.dataset(directory, schema=SWEEP_SCHEMA, format=parquet)
    except (OSError, pa.ArrowException) as exc:
        raise DatabaseError(f"cannot open the samples of {str(out)!r}: {exc}") from exc


def _read(
    out: str | os.PathLike[str],
    columns: list[str] | None = None,
    dataset: ds.Dataset | None = None,
) -> pa.Table:
    """The samples of ``out`` (of ``dataset``, its files as already listed, when given)."""
    try:
        return (_dataset(out) if dataset is None else dataset).to_table(columns=columns)
    except (OSError, pa.ArrowException) as exc:
        raise DatabaseError(
            f"cannot read the samples of {str(out)!r}: {exc}; a damaged part file is named "
            "above: delete it and rerun the same `grasplens sweep` to simulate its samples again"
        ) from exc


def _check_committed(out: str | os.PathLike[str]) -> ds.Dataset:
    """The samples dataset of ``out``, its files checked: refuses samples lost since they were
    committed, of another run, or unreadable (see :func:`grasplens.database.ledger.compare`)."""
    run_id = run_id_of(out)
    ledger = read_ledger(out, run_id)  # before the listing: a sweep may commit in between
    dataset = _dataset(out)
    files = {Path(os.path.relpath(f, out)).as_posix(): f for f in getattr(dataset, "files", [])}
    found = compare(out, run_id, files, SAMPLES_DIR, ledger)
    refusal = found.refusal(out, "grasplens sweep", SAMPLES_DIR)
    if refusal is not None:
        raise DatabaseError(f"{str(out)!r} fails verification: {refusal}")
    return dataset


def stored_sample_ids(out: str | os.PathLike[str]) -> np.ndarray:
    """The distinct sample ids stored in ``out``, ascending ((n,) int64)."""
    ids = _read(out, ["sample_id"]).column("sample_id").to_numpy()
    return np.unique(ids.astype(np.int64))


def read_sweep(out: str | os.PathLike[str]) -> pd.DataFrame:
    """The samples of the sweep folder ``out``, verified, as a DataFrame sorted by sample_id
    (columns :data:`SWEEP_SCHEMA`; x, y paper units, angle rad, force the level 1..10).

    Raises
    ------
    DatabaseError
        ``out`` is not a sweep folder, a part file cannot be read, a committed part file is
        missing or changed, a part file is another run's, a sample id is stored twice or lies
        outside the plan (0 .. samples-1); the message names the files or the ids.

    Warns
    -----
    IncompleteDatabaseWarning
        Fewer samples are stored than planned (the run was stopped): what is stored is returned.
    """
    config = sweep_config(out)
    samples = config.get("samples")
    if isinstance(samples, bool) or not isinstance(samples, int) or samples < 0:
        raise DatabaseError(
            f"{str(Path(out, RUN_FILE))!r}: samples={samples!r}; expected a non-negative integer"
        )
    table = _read(out, dataset=_check_committed(out))  # the files checked are those read
    ids = table.column("sample_id").to_numpy().astype(np.int64)
    unique, counts = np.unique(ids, return_counts=True)
    twice = unique[counts > 1]
    if len(twice):
        raise DatabaseError(
            f"{str(out)!r} stores sample ids {_ids_text(twice)} more than once; expected each "
            "once (was the folder written by two processes?). Delete the folder's duplicate "
            "part files or rerun into a new --out"
        )
    outside = unique[(unique < 0) | (unique >= samples)]
    if len(outside):
        raise DatabaseError(
            f"{str(out)!r} stores sample ids {_ids_text(outside)} outside its plan "
            f"(0 .. {samples - 1}); expected only planned ids. Rerun into a new --out"
        )
    if len(unique) < samples:
        warnings.warn(
            f"{str(out)!r} holds {len(unique)} of {samples} planned samples "
            f"({samples - len(unique)} missing); rerun the same `grasplens sweep` command with "
            "the same --out to finish it",
            IncompleteDatabaseWarning,
            stacklevel=2,
        )
    frame = table.to_pandas()
    return frame.sort_values("sample_id", kind="stable").reset_index(drop=True)

"""The on-disk grasp database of a run: ``run.json`` plus a hive-partitioned Parquet dataset.

Write inside :func:`lock_run` (one writer per folder) with :func:`open_run` then
:func:`write_batch` as trials finish (each file appears atomically, so a killed run loses only
the trials in flight); resume with :func:`stored_ids`; read back with :func:`read`,
:func:`read_table`, :func:`read_run_config`, :func:`read_run_plan` and :func:`summary`, which
verify the database first; check everything with :func:`verify` (``grasplens db verify``).
Also here, imported on use: :mod:`grasplens.database.sweep` (seed 003's parameter-sweep
folders) and :mod:`grasplens.database.acronym` (ACRONYM HDF5 grasp files, in and out; h5py).
"""

from grasplens.database.lock import lock_run
from grasplens.database.reader import read, read_run_config, read_run_plan, read_table, summary
from grasplens.database.schema import (
    COLUMN_DOCS,
    OUTCOMES,
    TRIAL_SCHEMA,
    empty_table,
    rows_to_table,
)
from grasplens.database.verify import PartitionFiles, VerifyReport, verify
from grasplens.database.writer import RunInfo, open_run, stored_ids, write_batch

__all__ = [
    "COLUMN_DOCS",
    "OUTCOMES",
    "TRIAL_SCHEMA",
    "PartitionFiles",
    "RunInfo",
    "VerifyReport",
    "empty_table",
    "lock_run",
    "open_run",
    "read",
    "read_run_config",
    "read_run_plan",
    "read_table",
    "rows_to_table",
    "stored_ids",
    "summary",
    "verify",
    "write_batch",
]

"""The on-disk grasp database of a run: ``run.json`` plus a hive-partitioned Parquet dataset.

Write with :func:`open_run` then :func:`write_batch` as trials finish (each file appears
atomically, so a killed run loses only the trials in flight); resume with :func:`stored_ids`;
read back with :func:`read`, :func:`read_table`, :func:`read_run_config` and :func:`summary`.
"""

from grasplens.database.reader import read, read_run_config, read_table, summary
from grasplens.database.schema import (
    COLUMN_DOCS,
    OUTCOMES,
    TRIAL_SCHEMA,
    empty_table,
    rows_to_table,
)
from grasplens.database.writer import RunInfo, open_run, stored_ids, write_batch

__all__ = [
    "COLUMN_DOCS",
    "OUTCOMES",
    "TRIAL_SCHEMA",
    "RunInfo",
    "empty_table",
    "open_run",
    "read",
    "read_run_config",
    "read_table",
    "rows_to_table",
    "stored_ids",
    "summary",
    "write_batch",
]

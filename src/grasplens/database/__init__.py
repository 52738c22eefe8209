"""The on-disk grasp database of a run: ``run.json`` plus a hive-partitioned Parquet dataset.

Write inside :func:`lock_run` (one writer per folder) with :func:`open_run` then
:func:`write_batch` as trials finish (each file appears atomically, carries the run's identity
and is recorded in the run's ledger, so a killed run loses only the trials in flight and a part
lost or replaced later is noticed); resume with :func:`stored_ids`; read back with
:func:`read`, :func:`read_table`, :func:`read_run_config`, :func:`read_run_plan` and
:func:`summary`, which verify the database first; check everything with :func:`verify`
(``grasplens db verify``: complete, unfinished, lost, foreign or damaged).
Also here, imported on use: :mod:`grasplens.database.sweep` (seed 003's parameter-sweep
folders) and :mod:`grasplens.database.acronym` (ACRONYM HDF5 grasp files, in and out; h5py).

Every name is imported from its module on first use (``_EXPORTS``; see
:mod:`grasplens`), so importing the package loads none of them.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

# Also the name of a submodule: bound now, since importing that submodule (which the package's
# own modules do) would set the attribute to the module instead.
from grasplens.database.verify import verify

if TYPE_CHECKING:
    from grasplens.database.lock import lock_run
    from grasplens.database.reader import read, read_run_config, read_run_plan, read_table, summary
    from grasplens.database.schema import (
        COLUMN_DOCS,
        OUTCOMES,
        TRIAL_SCHEMA,
        empty_table,
        rows_to_table,
    )
    from grasplens.database.verify import PartitionFiles, VerifyReport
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

#: Where each lazily imported name of ``__all__`` is defined.
_EXPORTS: dict[str, str] = {
    "COLUMN_DOCS": "grasplens.database.schema",
    "OUTCOMES": "grasplens.database.schema",
    "TRIAL_SCHEMA": "grasplens.database.schema",
    "PartitionFiles": "grasplens.database.verify",
    "RunInfo": "grasplens.database.writer",
    "VerifyReport": "grasplens.database.verify",
    "empty_table": "grasplens.database.schema",
    "lock_run": "grasplens.database.lock",
    "open_run": "grasplens.database.writer",
    "read": "grasplens.database.reader",
    "read_run_config": "grasplens.database.reader",
    "read_run_plan": "grasplens.database.reader",
    "read_table": "grasplens.database.reader",
    "rows_to_table": "grasplens.database.schema",
    "stored_ids": "grasplens.database.writer",
    "summary": "grasplens.database.reader",
    "write_batch": "grasplens.database.writer",
}

if not TYPE_CHECKING:  # type checkers see the imports above, not a catch-all __getattr__

    def __getattr__(name: str) -> object:
        from grasplens import _lazy_attribute

        return _lazy_attribute(__name__, _EXPORTS, name)

    def __dir__() -> list[str]:
        return sorted({*globals(), *__all__})

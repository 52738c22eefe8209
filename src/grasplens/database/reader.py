"""Reading a run's grasp database: trials as a pandas DataFrame or Arrow table, and their summary.

Every reader checks first that the folder is a grasplens output (it has a readable ``run.json``)
and returns rows in a stable order (object, gripper, preshape, context, hypothesis_id), with the
partition columns as plain strings holding the original names. Writing is
:mod:`grasplens.database.writer`; cross-context analysis lives elsewhere.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pyarrow as pa
import pyarrow.dataset as ds
import pyarrow.parquet as pq

from grasplens.database.layout import RUN_FILE, read_run_file, trials_dataset
from grasplens.database.schema import KEY_COLUMNS, OUTCOMES, TRIAL_SCHEMA
from grasplens.errors import DatabaseError
from grasplens.outcomes import COLLISION_OUTCOMES

if TYPE_CHECKING:  # pandas is imported on use: workers that only write never pay for it
    import pandas as pd

__all__ = ["read", "read_run_config", "read_table", "summary"]

#: Outcomes that were never simulated because the gripper started in collision.

Filters = ds.Expression | Sequence[Any] | None


def _check_database(out: str | os.PathLike[str]) -> tuple[Path, dict[str, Any]]:
    out = Path(out)
    if not out.exists():
        raise DatabaseError(f"no grasp database at {str(out)!r}: the folder does not exist")
    if not out.is_dir():
        raise DatabaseError(f"no grasp database at {str(out)!r}: it is not a folder")
    run_file = out / RUN_FILE
    if not run_file.is_file():
        raise DatabaseError(
            f"{str(out)!r} is not a grasplens database: it has no {RUN_FILE} "
            "(pass the --out folder of a grasplens run)"
        )
    return out, read_run_file(run_file)


def read_run_config(out: str | os.PathLike[str]) -> dict[str, Any]:
    """The configuration a run was started with (``run.json``'s ``config``, without versions).

    Raises
    ------
    DatabaseError
        ``out`` is missing, has no ``run.json``, or its ``run.json`` is unreadable.
    """
    return _check_database(out)[1]["config"]


def _expression(filters: Filters) -> ds.Expression | None:
    if filters is None or isinstance(filters, ds.Expression):
        return filters
    try:
        return pq.filters_to_expression(filters)
    except (TypeError, ValueError, pa.ArrowException) as exc:
        raise DatabaseError(
            f"invalid filters {filters!r}: expected a pyarrow.dataset expression or a list of "
            f"(column, op, value) tuples: {exc}"
        ) from exc


def read_table(
    out: str | os.PathLike[str],
    *,
    columns: Sequence[str] | None = None,
    filters: Filters = None,
) -> pa.Table:
    """All trials of a database as an Arrow table of :data:`TRIAL_SCHEMA` (or ``columns``).

    Parameters
    ----------
    out
        An output folder written by :func:`grasplens.database.open_run` / ``write_batch``.
    columns
        Only these columns, in this order; default all.
    filters
        A ``pyarrow.dataset`` expression, or pyarrow.parquet-style tuples
        (``[("context", "=", "table:0")]``); partition filters prune whole folders.

    Raises
    ------
    DatabaseError
        ``out`` is not a readable grasplens database, a column is unknown, or a file is corrupt.
    """
    out, _ = _check_database(out)
    wanted = list(TRIAL_SCHEMA.names if columns is None else columns)
    unknown = [c for c in wanted if c not in TRIAL_SCHEMA.names]
    if unknown:
        raise DatabaseError(
            f"unknown column(s) {unknown}; expected names from TRIAL_SCHEMA "
            f"({', '.join(TRIAL_SCHEMA.names)})"
        )
    scan = wanted + [k for k in KEY_COLUMNS if k not in wanted]
    try:
        table = trials_dataset(out).to_table(columns=scan, filter=_expression(filters))
    except (OSError, pa.ArrowException) as exc:
        raise DatabaseError(f"cannot read trials of {str(out)!r}: {exc}") from exc
    table = table.sort_by([(k, "ascending") for k in KEY_COLUMNS])
    return table.select(wanted)


def read(
    out: str | os.PathLike[str],
    *,
    columns: Sequence[str] | None = None,
    filters: Filters = None,
) -> pd.DataFrame:
    """All trials of a database as a DataFrame, one row per trial; see :func:`read_table`.

    List columns (contacts) hold one numpy array per row.
    """
    return read_table(out, columns=columns, filters=filters).to_pandas()


def summary(out: str | os.PathLike[str], *, filters: Filters = None) -> pd.DataFrame:
    """Outcome counts and success rates per (object, gripper, preshape, context).

    Columns: ``n`` (all trials), ``n_collision`` (``collision`` + ``object_collision``, never
    simulated), ``n_simulated`` (``n - n_collision``), ``n_success``,
    ``success_rate`` (``n_success / n_simulated``: seed 001 Table 2 without colliding grasps),
    ``success_rate_all`` (``n_success / n``: with colliding grasps), and ``n_outcome_<outcome>``
    for every outcome in :data:`OUTCOMES`. A rate with a zero denominator is NaN.

    Raises
    ------
    DatabaseError
        As :func:`read_table`.
    """
    keys = list(KEY_COLUMNS[:4])
    import pandas as pd

    frame = read_table(out, columns=[*keys, "outcome"], filters=filters).to_pandas()
    outcome_columns = [f"n_outcome_{o}" for o in OUTCOMES]
    # One indicator column per outcome, summed per group: no cartesian product of the keys, and
    # an empty database gives an empty frame with the same columns.
    indicators = pd.DataFrame(
        {f"n_outcome_{o}": (frame["outcome"] == o).astype(np.int64) for o in OUTCOMES},
        index=frame.index,
    )
    counts = pd.concat([frame[keys], indicators], axis=1).groupby(keys, sort=True).sum()
    result = pd.DataFrame(index=counts.index)
    result["n"] = counts[outcome_columns].sum(axis=1).astype(np.int64)
    result["n_collision"] = counts[[f"n_outcome_{o}" for o in COLLISION_OUTCOMES]].sum(axis=1)
    result["n_collision"] = result["n_collision"].astype(np.int64)
    result["n_simulated"] = result["n"] - result["n_collision"]
    result["n_success"] = counts["n_outcome_success"].astype(np.int64)
    simulated = result["n_simulated"].where(result["n_simulated"] > 0)
    result["success_rate"] = result["n_success"] / simulated
    result["success_rate_all"] = result["n_success"] / result["n"].where(result["n"] > 0)
    result = pd.concat([result, counts[outcome_columns].astype(np.int64)], axis=1)
    return result.reset_index()

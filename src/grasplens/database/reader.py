"""Reading a run's grasp database: trials as a pandas DataFrame or Arrow table, and their summary.

Every reader checks first that the folder is a grasplens output (it has a readable ``run.json``)
and returns rows in a stable order (object, gripper, preshape, context, hypothesis_id), with the
partition columns as plain strings holding the original names. Reading verifies (unless told
``verify=False``): Parquet page checksums of everything read; a committed part file missing or
changed (lost: against the run's ledger, by size), a part file of another run or of none
(foreign: by the run identity in its footer), a key stored twice, a row outside the run's plan,
or a file in ``trials/`` that is not a part file is a :class:`DatabaseError` naming the folder,
the file and what to do, and pointing at ``grasplens db verify``; fewer rows than planned, or a
part of this run not yet ledgered, is an :class:`~grasplens.errors.IncompleteDatabaseWarning`.
The checks use the ledger, the part files' footers and the key columns, which every read scans
anyway. Writing is :mod:`grasplens.database.writer`; cross-context analysis
lives elsewhere.
"""

from __future__ import annotations

import os
import warnings
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, TypeAlias

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from grasplens.database.layout import (
    RUN_FILE,
    TRIALS_DIR,
    part_file_partition,
    read_run_file,
    run_plan,
    trials_dataset,
)
from grasplens.database.ledger import LEDGER_FILE, Ledger, compare, doc_run_id, read_ledger
from grasplens.database.schema import KEY_COLUMNS, OUTCOMES, TRIAL_SCHEMA
from grasplens.database.sweep import refuse_sweep_folder
from grasplens.database.verify import (
    check_keys,
    incomplete_text,
    resume_command,
    verify_folder,
)
from grasplens.errors import DatabaseError, IncompleteDatabaseWarning
from grasplens.outcomes import COLLISION_OUTCOMES

if TYPE_CHECKING:  # pandas (and pyarrow.dataset, which loads it) imported on use: workers
    # that only write, and a new run, never pay for them
    import pandas as pd
    import pyarrow.dataset as ds

__all__ = ["read", "read_run_config", "read_run_plan", "read_table", "summary"]

#: Outcomes that were never simulated because the gripper started in collision.

Filters: TypeAlias = "ds.Expression | Sequence[Any] | None"


def _check_database(out: str | os.PathLike[str]) -> tuple[Path, dict[str, Any]]:
    if not os.fspath(out):
        raise DatabaseError("no grasp database at '': the folder name is empty")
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
    doc = read_run_file(run_file)
    refuse_sweep_folder(out, doc)
    return out, doc


def read_run_config(out: str | os.PathLike[str]) -> dict[str, Any]:
    """The configuration a run was started with (``run.json``'s ``config``, without versions).

    Raises
    ------
    DatabaseError
        ``out`` is missing, has no ``run.json``, or its ``run.json`` is unreadable.
    """
    return _check_database(out)[1]["config"]


def read_run_plan(out: str | os.PathLike[str]) -> dict[str, Any] | None:
    """The plan a run recorded in ``run.json`` (objects, gripper, preshapes, contexts, hypotheses,
    hypothesis_ids, and what else the runner stored), or None for a run.json without one.

    Raises
    ------
    DatabaseError
        As :func:`read_run_config`, or the plan lacks a key or has a value of the wrong type.
    """
    out, doc = _check_database(out)
    return run_plan(doc, out / RUN_FILE)


def _expression(filters: Filters) -> ds.Expression | None:
    import pyarrow.dataset as ds

    if filters is None or isinstance(filters, ds.Expression):
        return filters
    try:
        return pq.filters_to_expression(filters)
    except (TypeError, ValueError, pa.ArrowException) as exc:
        raise DatabaseError(
            f"invalid filters {filters!r}: expected a pyarrow.dataset expression or a list of "
            f"(column, op, value) tuples: {exc}"
        ) from exc


def _verify_advice(out: Path) -> str:
    return (
        f"run `grasplens db verify {out}` for the full report, or read with verify=False to "
        "read it anyway"
    )


def _relative(path: str, base: Path) -> Path:
    try:
        return Path(path).relative_to(base)
    except ValueError:  # pyarrow spelled the folder differently; the full path still names it
        return Path(path)


def _check_files(out: Path, dataset: ds.Dataset) -> None:
    """Refuse files the dataset would read that are not part files (cheap: names only)."""
    trials = out / TRIALS_DIR
    stray = [
        str(Path(TRIALS_DIR, rel))
        for rel in (_relative(f, trials) for f in getattr(dataset, "files", []))
        if part_file_partition(rel) is None
    ]
    if stray:
        shown = ", ".join(repr(f) for f in stray[:5]) + (" ..." if len(stray) > 5 else "")
        raise DatabaseError(
            f"{str(out)!r} fails verification: {len(stray)} file(s) in {TRIALS_DIR}/ are not "
            f"part files (object=<o>/gripper=<g>/context=<c>/<name>.parquet) but would be read: "
            f"{shown}; move them out of {TRIALS_DIR}/; {_verify_advice(out)}"
        )


def _check_parts(
    out: Path, doc: Mapping[str, Any], dataset: ds.Dataset, ledger: Ledger
) -> tuple[str, ...]:
    """Refuse lost, foreign and unreadable part files and a damaged ledger (cheap: sizes and
    the footers of the files the ledger lacks); the part files of this run not yet ledgered.
    ``ledger`` was read before ``dataset`` listed its files (see :func:`compare`)."""
    trials = out / TRIALS_DIR
    files = {
        Path(TRIALS_DIR, _relative(f, trials)).as_posix(): f for f in getattr(dataset, "files", [])
    }
    found = compare(out, doc_run_id(doc, out / RUN_FILE), files, TRIALS_DIR, ledger)
    refusal = found.refusal(out, resume_command(doc["config"]), TRIALS_DIR)
    if refusal is not None:
        raise DatabaseError(f"{str(out)!r} fails verification: {refusal}; {_verify_advice(out)}")
    return found.unledgered


def _read_error(out: Path, dataset: ds.Dataset, columns: list[str], exc: Exception) -> Exception:
    """The error of a failed scan, naming the part file that fails (found by reading each)."""
    for fragment in dataset.get_fragments():
        try:
            fragment.to_table(schema=dataset.schema, columns=columns)
        except (OSError, pa.ArrowException) as bad:
            shown = str(_relative(fragment.path, out))
            return DatabaseError(
                f"cannot read trials of {str(out)!r}: part file {shown!r} is corrupt or not "
                f"what grasplens writes ({' '.join(str(bad).split())}); restore it or delete it "
                f"(a resume re-simulates its trials); {_verify_advice(out)}"
            )
    return DatabaseError(f"cannot read trials of {str(out)!r}: {exc}")


def _check_keys(
    out: Path, doc: Mapping[str, Any], keys: pa.Table, unledgered: Sequence[str] = ()
) -> None:
    """Refuse duplicates and rows outside the plan; warn when planned rows are missing, or else
    when parts of this run are not ledgered yet."""
    plan = run_plan(doc, out / RUN_FILE)
    found = check_keys(keys, plan, detail=False)
    if not found.ok:
        # Rare: a second, per-file pass over the key columns names the files.
        report = verify_folder(out, doc, full=False)
        problems = report.errors() or [
            f"{found.duplicate_rows:,} duplicate row(s), {found.outside_rows:,} row(s) outside "
            "the plan"
        ]
        raise DatabaseError(
            f"{str(out)!r} fails verification: " + "; ".join(problems) + f"; {_verify_advice(out)}"
        )
    planned, complete = found.planned, found.complete_rows  # both None without a plan
    command = resume_command(doc["config"])
    if planned is not None and complete is not None and complete < planned:
        warnings.warn(
            incomplete_text(str(out), complete, planned, command),
            IncompleteDatabaseWarning,
            stacklevel=3,
        )
    elif unledgered:
        warnings.warn(
            f"{str(out)!r} is unfinished: {len(unledgered):,} part file(s) of this run are not "
            f"in {LEDGER_FILE} yet (the run was stopped); rerun the same `{command}` command "
            f"with --out {out} to finish",
            IncompleteDatabaseWarning,
            stacklevel=3,
        )


def read_table(
    out: str | os.PathLike[str],
    *,
    columns: Sequence[str] | None = None,
    filters: Filters = None,
    verify: bool = True,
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
    verify
        Check the whole database's keys first (see the module docstring). Page checksums of
        what is read are verified either way.

    Raises
    ------
    DatabaseError
        ``out`` is not a readable grasplens database, a column is unknown, or a file is corrupt
        (named); with ``verify``, also when a committed part file is missing or changed (lost),
        a part file is another run's or no run's (foreign), the ledger is missing or damaged, a
        key is stored twice, a row is outside the run's plan or a file in ``trials/`` is not a
        part file.

    Warns
    -----
    IncompleteDatabaseWarning
        With ``verify``: the database holds fewer trials than its plan (a run stopped early),
        or parts of this run are not ledgered yet (a run killed as it wrote).
    """
    out, doc = _check_database(out)
    wanted = list(TRIAL_SCHEMA.names if columns is None else columns)
    unknown = [c for c in wanted if c not in TRIAL_SCHEMA.names]
    if unknown:
        raise DatabaseError(
            f"unknown column(s) {unknown}; expected names from TRIAL_SCHEMA "
            f"({', '.join(TRIAL_SCHEMA.names)})"
        )
    scan = wanted + [k for k in KEY_COLUMNS if k not in wanted]
    expression = _expression(filters)
    # The ledger before the listing: a run writing now may commit parts in between.
    ledger = read_ledger(out, doc_run_id(doc, out / RUN_FILE)) if verify else None
    dataset = trials_dataset(out)
    unledgered: tuple[str, ...] = ()
    if ledger is not None:
        _check_files(out, dataset)
        unledgered = _check_parts(out, doc, dataset, ledger)
    try:
        table = dataset.to_table(columns=scan, filter=expression)
        # With a filter the read sees part of the rows; the checks need all keys.
        keys = None if expression is None or not verify else dataset.to_table(list(KEY_COLUMNS))
    except (OSError, pa.ArrowException) as exc:
        raise _read_error(out, dataset, scan, exc) from exc
    if verify:
        _check_keys(out, doc, table.select(list(KEY_COLUMNS)) if keys is None else keys, unledgered)
    table = table.sort_by([(k, "ascending") for k in KEY_COLUMNS])
    return table.select(wanted)


def read(
    out: str | os.PathLike[str],
    *,
    columns: Sequence[str] | None = None,
    filters: Filters = None,
    verify: bool = True,
) -> pd.DataFrame:
    """All trials of a database as a DataFrame, one row per trial; see :func:`read_table`
    (verification, errors and warnings as there).

    List columns (contacts) hold one numpy array per row.
    """
    return read_table(out, columns=columns, filters=filters, verify=verify).to_pandas()


def summary(
    out: str | os.PathLike[str], *, filters: Filters = None, verify: bool = True
) -> pd.DataFrame:
    """Outcome counts and success rates per (object, gripper, preshape, context).

    Columns: ``n`` (all trials), ``n_collision`` (``collision`` + ``object_collision``, never
    simulated), ``n_simulated`` (``n - n_collision``), ``n_success``,
    ``success_rate`` (``n_success / n_simulated``: seed 001 Table 2 without colliding grasps),
    ``success_rate_all`` (``n_success / n``: with colliding grasps), and ``n_outcome_<outcome>``
    for every outcome in :data:`OUTCOMES`. A rate with a zero denominator is NaN.

    Raises
    ------
    DatabaseError
        As :func:`read_table` (a database that fails verification is refused).

    Warns
    -----
    IncompleteDatabaseWarning
        As :func:`read_table`.
    """
    keys = list(KEY_COLUMNS[:4])
    import pandas as pd

    table = read_table(out, columns=[*keys, "outcome"], filters=filters, verify=verify)
    frame = table.to_pandas()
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

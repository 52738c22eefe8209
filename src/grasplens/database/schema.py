"""The Arrow schema of one simulated grasp trial, and the checks that turn rows into a table of it.

This module is the single definition of what a row of the grasp database holds (names, types,
units, frames) and the boundary where caller data is validated before it is written. One table,
:data:`TRIAL_COLUMNS`, lists the columns with where their values come from; the schema, the
column docs, the required and contact columns and the rows :func:`grasplens.sim.batch.trial_table`
builds are all derived from it. It does not touch the disk; :mod:`grasplens.database.writer` and
:mod:`grasplens.database.reader` do.
"""

from __future__ import annotations

import enum
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc

from grasplens.database import arrow
from grasplens.errors import DatabaseError
from grasplens.outcomes import OUTCOMES

__all__ = [
    "COLUMN_DOCS",
    "CONTACT_COLUMNS",
    "KEY_COLUMNS",
    "OUTCOMES",
    "PARTITION_COLUMNS",
    "REQUIRED_COLUMNS",
    "RESULT_COLUMNS",
    "TRIAL_COLUMNS",
    "TRIAL_SCHEMA",
    "Column",
    "Origin",
    "conform_table",
    "empty_table",
    "names_of",
    "rows_to_table",
    "schema_of",
]


#: The hive partition columns, in directory order: ``object=.../gripper=.../context=...``.
PARTITION_COLUMNS: tuple[str, ...] = ("object", "gripper", "context")

#: A trial is identified by these; also the stable sort order of everything the reader returns.
KEY_COLUMNS: tuple[str, ...] = ("object", "gripper", "preshape", "context", "hypothesis_id")


class Origin(enum.Enum):
    """Where a column's values come from when a batch of finished trials becomes rows."""

    TASK = "task"  # one value for the whole batch: what was simulated, with which seed
    HYPOTHESIS = "hypothesis"  # one component of an array of the sampled hypotheses
    RESULT = "result"  # the attribute of the same name of each trial's result
    CONTACTS = "contacts"  # a per-contact array attribute of each trial's result, same name


@dataclass(frozen=True)
class Column:
    """One column of the grasp database: everything the schema, the docs and the rows use.

    name : column name; for ``Origin.RESULT`` and ``Origin.CONTACTS`` also the attribute of
        :class:`grasplens.sim.TrialResult` it is read from.
    type : Arrow type. doc : meaning, unit and frame (stored in the field's metadata).
    origin : where the values come from (:class:`Origin`).
    required : a row without a value here is refused.
    source : for ``Origin.HYPOTHESIS``, the array of :class:`grasplens.sim.Hypotheses` and its
        column (None: the array is one-dimensional). A null array gives nulls.
    """

    name: str
    type: pa.DataType
    doc: str
    origin: Origin
    required: bool = False
    source: tuple[str, int | None] | None = None

    def __post_init__(self) -> None:
        if (self.source is None) == (self.origin is Origin.HYPOTHESIS):
            expected = (
                "a source (array of Hypotheses, column or None)"
                if self.origin is Origin.HYPOTHESIS
                else "no source (only Origin.HYPOTHESIS columns have one)"
            )
            raise DatabaseError(
                f"column {self.name!r} of origin {self.origin.name} has source "
                f"{self.source!r}; expected {expected}"
            )


_VEC3 = pa.list_(pa.float64(), 3)
_F64 = pa.float64()
_TASK, _HYP, _RES, _CON = Origin.TASK, Origin.HYPOTHESIS, Origin.RESULT, Origin.CONTACTS

#: The one definition of a trial row, in stored column order. Adding a stored metric: one
#: ``Column(name, type, doc, Origin.RESULT)`` here and the attribute (with its default) on
#: :class:`grasplens.sim.TrialResult`, which a test checks against this table.
TRIAL_COLUMNS: tuple[Column, ...] = (
    Column("hypothesis_id", pa.int64(), "grasp hypothesis id, shared across contexts", _HYP,
           required=True, source=("ids", None)),
    Column("object", pa.string(), "object name (partition column)", _TASK, required=True),
    Column("gripper", pa.string(), "gripper name (partition column)", _TASK, required=True),
    Column("preshape", pa.string(), "gripper preshape name", _TASK, required=True),
    Column("context", pa.string(),
           "context name, e.g. 'free_float' or 'table:0' (partition column)", _TASK,
           required=True),
    Column("outcome", pa.string(), f"one of {', '.join(OUTCOMES)}", _RES, required=True),
    Column("reason", pa.string(),
           "why the outcome, e.g. the MuJoCo warning of a sim_failure; nullable", _RES),
    Column("pos_x", _F64, "TCP position x, metres, object frame", _HYP, source=("pos", 0)),
    Column("pos_y", _F64, "TCP position y, metres, object frame", _HYP, source=("pos", 1)),
    Column("pos_z", _F64, "TCP position z, metres, object frame", _HYP, source=("pos", 2)),
    Column("quat_w", _F64, "TCP orientation quaternion w (scalar first), object frame", _HYP,
           source=("quat", 0)),
    Column("quat_x", _F64, "TCP orientation quaternion x, object frame", _HYP,
           source=("quat", 1)),
    Column("quat_y", _F64, "TCP orientation quaternion y, object frame", _HYP,
           source=("quat", 2)),
    Column("quat_z", _F64, "TCP orientation quaternion z, object frame", _HYP,
           source=("quat", 3)),
    Column("offset_d", _F64,
           "sampled TCP offset d along the approach (context-transfer paper, eq. 2), m", _HYP,
           source=("offset", None)),
    Column("surface_x", _F64, "sampled surface point x, metres, object frame", _HYP,
           source=("surface", 0)),
    Column("surface_y", _F64, "sampled surface point y, metres, object frame", _HYP,
           source=("surface", 1)),
    Column("surface_z", _F64, "sampled surface point z, metres, object frame", _HYP,
           source=("surface", 2)),
    Column("contact_pos", pa.list_(_VEC3),
           "(n_contacts, 3) contact points after closing, m, object", _CON),
    Column("contact_normal", pa.list_(_VEC3),
           "(n_contacts, 3) unit contact normals, object frame, from the finger into the object",
           _CON),
    Column("contact_force", pa.list_(_F64), "(n_contacts,) normal contact force, newtons", _CON),
    Column("contact_finger", pa.list_(pa.int16()), "(n_contacts,) index of the touching finger",
           _CON),
    Column("n_contacts", pa.int32(), "number of finger-object contacts after closing", _RES),
    Column("finger_opening_cmd", _F64, "commanded finger opening, metres", _RES),
    Column("finger_opening", _F64, "finger opening reached after closing, metres", _RES),
    Column("disp_close", _F64, "centre-of-mass displacement during closing, metres", _RES),
    Column("disp_lift", _F64,
           "centre-of-mass displacement relative to the gripper during lift, m", _RES),
    Column("q1", _F64, "visual metric Q1: regularity of the grasp polygon seen from below, 0-1",
           _RES),
    Column("q2", _F64, "visual metric Q2: 1 - |com - polygon centroid| / d_max, seen from below",
           _RES),
    Column("q3", _F64, "visual metric Q3: area of the grasp polygon seen from below, m^2", _RES),
    Column("sim_time", _F64, "simulated time of the trial, seconds", _RES),
    Column("wall_time", _F64, "wall-clock time of the trial, seconds", _RES),
    Column("steps", pa.int32(), "MuJoCo steps the trial took", _RES),
    Column("seed", pa.int64(), "random seed of the trial", _TASK),
    Column("parent_id", pa.int64(),
           "hypothesis a neighbourhood trial perturbs; null otherwise", _HYP,
           source=("parent_ids", None)),
)  # fmt: skip


def names_of(origin: Origin, columns: Sequence[Column] = TRIAL_COLUMNS) -> tuple[str, ...]:
    """The names of the ``columns`` whose values come from ``origin``, in column order."""
    return tuple(c.name for c in columns if c.origin is origin)


def schema_of(columns: Sequence[Column]) -> pa.Schema:
    """The Arrow schema of ``columns``: nullable fields, each doc in its metadata."""
    return pa.schema(
        [pa.field(c.name, c.type, nullable=True, metadata={"doc": c.doc}) for c in columns]
    )


#: A row without one of these (or with a null in it) is refused.
REQUIRED_COLUMNS: tuple[str, ...] = tuple(c.name for c in TRIAL_COLUMNS if c.required)

#: Per-contact list columns; in one row they all have the same length (``n_contacts``).
CONTACT_COLUMNS: tuple[str, ...] = names_of(Origin.CONTACTS)

#: The columns that are one attribute each of a trial's result, by the same name.
RESULT_COLUMNS: tuple[str, ...] = names_of(Origin.RESULT)

COLUMN_DOCS: dict[str, str] = {c.name: c.doc for c in TRIAL_COLUMNS}

TRIAL_SCHEMA: pa.Schema = schema_of(TRIAL_COLUMNS)

_ALLOWED = ", ".join(repr(o) for o in OUTCOMES)


def empty_table() -> pa.Table:
    """A table of :data:`TRIAL_SCHEMA` with no rows."""
    return TRIAL_SCHEMA.empty_table()


def _plain(value: Any) -> Any:
    """Numpy arrays and scalars to Python lists and numbers, which ``pa.array`` always accepts."""
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    return value


def rows_to_table(rows: Sequence[Mapping[str, Any]]) -> pa.Table:
    """Validate trial rows (one dict per trial) and build a table of :data:`TRIAL_SCHEMA`.

    Keys missing from a row that are not in :data:`REQUIRED_COLUMNS` become nulls; contact
    columns accept ``(n, 3)`` / ``(n,)`` numpy arrays.

    Raises
    ------
    DatabaseError
        A row lacks a required column, has an unknown column, an unknown outcome, a value of the
        wrong type, or contact columns of different lengths.
    """
    known = set(TRIAL_SCHEMA.names)
    for i, row in enumerate(rows):
        unknown = sorted(set(row) - known)
        if unknown:
            raise DatabaseError(
                f"row {i} has unknown column(s) {unknown}; expected names from TRIAL_SCHEMA "
                f"({', '.join(TRIAL_SCHEMA.names)})"
            )
        for name in REQUIRED_COLUMNS:
            if row.get(name) is None:
                raise DatabaseError(
                    f"row {i} lacks required column {name!r} "
                    f"(required: {', '.join(REQUIRED_COLUMNS)})"
                )
    arrays = []
    for field in TRIAL_SCHEMA:
        values = [_plain(row.get(field.name)) for row in rows]
        try:
            arrays.append(pa.array(values, type=field.type))
        except (pa.ArrowInvalid, pa.ArrowTypeError, TypeError, ValueError, OverflowError) as exc:
            raise DatabaseError(
                f"column {field.name!r} cannot be stored as {field.type}: {exc}"
            ) from exc
    return conform_table(pa.Table.from_arrays(arrays, schema=TRIAL_SCHEMA))


def conform_table(table: pa.Table) -> pa.Table:
    """Check a table of trials and return it with exactly :data:`TRIAL_SCHEMA` (order, types).

    Missing optional columns become nulls; present ones are cast to the schema's types.

    Raises
    ------
    DatabaseError
        A required column is missing or holds nulls, a column is unknown or cannot be cast, an
        outcome is not in :data:`OUTCOMES`, or contact columns of one row differ in length.
    """
    unknown = sorted(set(table.column_names) - set(TRIAL_SCHEMA.names))
    if unknown:
        raise DatabaseError(
            f"table has unknown column(s) {unknown}; expected names from TRIAL_SCHEMA "
            f"({', '.join(TRIAL_SCHEMA.names)})"
        )
    arrays = []
    for field in TRIAL_SCHEMA:
        if field.name not in table.column_names:
            if field.name in REQUIRED_COLUMNS:
                raise DatabaseError(
                    f"table lacks required column {field.name!r} "
                    f"(required: {', '.join(REQUIRED_COLUMNS)})"
                )
            arrays.append(pa.nulls(table.num_rows, type=field.type))
            continue
        column = table.column(field.name)
        if field.name in REQUIRED_COLUMNS and column.null_count:
            raise DatabaseError(
                f"required column {field.name!r} has {column.null_count} null value(s)"
            )
        try:
            arrays.append(column.cast(field.type))
        except (pa.ArrowInvalid, pa.ArrowNotImplementedError, pa.ArrowTypeError) as exc:
            raise DatabaseError(
                f"column {field.name!r} of type {column.type} cannot be stored as {field.type}: "
                f"{exc}"
            ) from exc
    out = pa.Table.from_arrays(arrays, schema=TRIAL_SCHEMA)
    if out.num_rows == 0:
        return out
    _check_outcomes(out)
    _check_contact_lengths(out)
    return out


def _check_outcomes(table: pa.Table) -> None:
    outcome = table.column("outcome")
    bad = pc.invert(pc.is_in(outcome, value_set=arrow.strings(OUTCOMES)))
    if pc.any(bad).as_py():
        unknown = sorted(set(pc.filter(outcome, bad).to_pylist()))
        raise DatabaseError(f"unknown outcome(s) {unknown}; expected one of {_ALLOWED}")


def _check_contact_lengths(table: pa.Table) -> None:
    true = arrow.scalar(True, pa.bool_())  # pa.scalar(True) would load pandas
    names = [*CONTACT_COLUMNS, "n_contacts"]
    lengths = [pc.list_value_length(table.column(n)).cast(pa.int64()) for n in CONTACT_COLUMNS]
    lengths.append(table.column("n_contacts").cast(pa.int64()))
    # Every pair, because a null (a column not recorded) compares as unknown and is skipped.
    for i in range(len(names)):
        for j in range(i + 1, len(names)):
            same = pc.fill_null(pc.equal(lengths[i], lengths[j]), true)
            if not pc.all(same).as_py():
                row = pc.index(same, arrow.scalar(False, pa.bool_())).as_py()
                raise DatabaseError(
                    f"row {row}: {names[i]!r} and {names[j]!r} have different lengths "
                    f"({lengths[i][row].as_py()} vs {lengths[j][row].as_py()}); "
                    "expected one entry per contact"
                )

"""The Arrow schema of one simulated grasp trial, and the checks that turn rows into a table of it.

This module is the single definition of what a row of the grasp database holds (names, types,
units, frames) and the boundary where caller data is validated before it is written. It does not
touch the disk; :mod:`grasplens.database.writer` and :mod:`grasplens.database.reader` do.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc

from grasplens.errors import DatabaseError
from grasplens.outcomes import OUTCOMES

__all__ = [
    "COLUMN_DOCS",
    "CONTACT_COLUMNS",
    "KEY_COLUMNS",
    "OUTCOMES",
    "PARTITION_COLUMNS",
    "REQUIRED_COLUMNS",
    "TRIAL_SCHEMA",
    "conform_table",
    "empty_table",
    "rows_to_table",
]


#: The hive partition columns, in directory order: ``object=.../gripper=.../context=...``.
PARTITION_COLUMNS: tuple[str, ...] = ("object", "gripper", "context")

#: A trial is identified by these; also the stable sort order of everything the reader returns.
KEY_COLUMNS: tuple[str, ...] = ("object", "gripper", "preshape", "context", "hypothesis_id")

#: A row without one of these (or with a null in it) is refused.
REQUIRED_COLUMNS: tuple[str, ...] = (
    "hypothesis_id",
    "object",
    "gripper",
    "preshape",
    "context",
    "outcome",
)

#: Per-contact list columns; in one row they all have the same length (``n_contacts``).
CONTACT_COLUMNS: tuple[str, ...] = (
    "contact_pos",
    "contact_normal",
    "contact_force",
    "contact_finger",
)

_VEC3 = pa.list_(pa.float64(), 3)

# (name, type, doc): units and frames live here, next to the type, and go into field metadata.
_COLUMNS: tuple[tuple[str, pa.DataType, str], ...] = (
    ("hypothesis_id", pa.int64(), "grasp hypothesis id, shared across contexts"),
    ("object", pa.string(), "object name (partition column)"),
    ("gripper", pa.string(), "gripper name (partition column)"),
    ("preshape", pa.string(), "gripper preshape name"),
    ("context", pa.string(), "context name, e.g. 'free_float' or 'table:0' (partition column)"),
    ("outcome", pa.string(), f"one of {', '.join(OUTCOMES)}"),
    ("reason", pa.string(), "why the outcome, e.g. the MuJoCo warning of a sim_failure; nullable"),
    ("pos_x", pa.float64(), "TCP position x, metres, object frame"),
    ("pos_y", pa.float64(), "TCP position y, metres, object frame"),
    ("pos_z", pa.float64(), "TCP position z, metres, object frame"),
    ("quat_w", pa.float64(), "TCP orientation quaternion w (scalar first), object frame"),
    ("quat_x", pa.float64(), "TCP orientation quaternion x, object frame"),
    ("quat_y", pa.float64(), "TCP orientation quaternion y, object frame"),
    ("quat_z", pa.float64(), "TCP orientation quaternion z, object frame"),
    ("offset_d", pa.float64(), "sampled TCP offset d along the approach (seed 001 eq. 2), metres"),
    ("surface_x", pa.float64(), "sampled surface point x, metres, object frame"),
    ("surface_y", pa.float64(), "sampled surface point y, metres, object frame"),
    ("surface_z", pa.float64(), "sampled surface point z, metres, object frame"),
    ("contact_pos", pa.list_(_VEC3), "(n_contacts, 3) contact points after closing, m, object"),
    (
        "contact_normal",
        pa.list_(_VEC3),
        "(n_contacts, 3) unit contact normals, object frame, from the finger into the object",
    ),
    ("contact_force", pa.list_(pa.float64()), "(n_contacts,) normal contact force, newtons"),
    ("contact_finger", pa.list_(pa.int16()), "(n_contacts,) index of the touching finger"),
    ("n_contacts", pa.int32(), "number of finger-object contacts after closing"),
    ("finger_opening_cmd", pa.float64(), "commanded finger opening, metres"),
    ("finger_opening", pa.float64(), "finger opening reached after closing, metres"),
    ("disp_close", pa.float64(), "object displacement during closing, metres"),
    ("disp_lift", pa.float64(), "object displacement relative to the gripper during lift, m"),
    ("q1", pa.float64(), "seed 000 Q1: regularity of the grasp polygon seen from below, 0-1"),
    ("q2", pa.float64(), "seed 000 Q2: 1 - |com - polygon centroid| / d_max, seen from below"),
    ("q3", pa.float64(), "seed 000 Q3: area of the grasp polygon seen from below, m^2"),
    ("sim_time", pa.float64(), "simulated time of the trial, seconds"),
    ("wall_time", pa.float64(), "wall-clock time of the trial, seconds"),
    ("steps", pa.int32(), "MuJoCo steps the trial took"),
    ("seed", pa.int64(), "random seed of the trial"),
    ("parent_id", pa.int64(), "hypothesis a neighbourhood trial perturbs; null otherwise"),
)

COLUMN_DOCS: dict[str, str] = {name: doc for name, _, doc in _COLUMNS}

TRIAL_SCHEMA: pa.Schema = pa.schema(
    [pa.field(name, typ, nullable=True, metadata={"doc": doc}) for name, typ, doc in _COLUMNS]
)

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
    bad = pc.invert(pc.is_in(outcome, value_set=pa.array(OUTCOMES)))
    if pc.any(bad).as_py():
        unknown = sorted(set(pc.filter(outcome, bad).to_pylist()))
        raise DatabaseError(f"unknown outcome(s) {unknown}; expected one of {_ALLOWED}")


def _check_contact_lengths(table: pa.Table) -> None:
    names = [*CONTACT_COLUMNS, "n_contacts"]
    lengths = [pc.list_value_length(table.column(n)).cast(pa.int64()) for n in CONTACT_COLUMNS]
    lengths.append(table.column("n_contacts").cast(pa.int64()))
    # Every pair, because a null (a column not recorded) compares as unknown and is skipped.
    for i in range(len(names)):
        for j in range(i + 1, len(names)):
            same = pc.fill_null(pc.equal(lengths[i], lengths[j]), True)
            if not pc.all(same).as_py():
                row = pc.index(same, False).as_py()
                raise DatabaseError(
                    f"row {row}: {names[i]!r} and {names[j]!r} have different lengths "
                    f"({lengths[i][row].as_py()} vs {lengths[j][row].as_py()}); "
                    "expected one entry per contact"
                )

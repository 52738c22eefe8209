"""Rows to Arrow: the checks at the boundary of the database and the schema's contract."""

from __future__ import annotations

import numpy as np
import pyarrow as pa
import pytest

from grasplens.database import COLUMN_DOCS, OUTCOMES, TRIAL_SCHEMA, empty_table, rows_to_table
from grasplens.database.schema import (
    CONTACT_COLUMNS,
    REQUIRED_COLUMNS,
    RESULT_COLUMNS,
    TRIAL_COLUMNS,
    Column,
    Origin,
    conform_table,
    names_of,
    schema_of,
)
from grasplens.errors import DatabaseError

EXPECTED_COLUMNS = [
    "hypothesis_id", "object", "gripper", "preshape", "context", "outcome", "reason",
    "pos_x", "pos_y", "pos_z", "quat_w", "quat_x", "quat_y", "quat_z", "offset_d",
    "surface_x", "surface_y", "surface_z",
    "contact_pos", "contact_normal", "contact_force", "contact_finger",
    "n_contacts", "finger_opening_cmd", "finger_opening", "disp_close", "disp_lift",
    "q1", "q2", "q3", "sim_time", "wall_time", "steps", "seed", "parent_id",
]  # fmt: skip


def test_schema_columns_types_and_docs() -> None:
    assert TRIAL_SCHEMA.names == EXPECTED_COLUMNS
    assert set(COLUMN_DOCS) == set(EXPECTED_COLUMNS)
    assert TRIAL_SCHEMA.field("contact_pos").type == pa.list_(pa.list_(pa.float64(), 3))
    assert TRIAL_SCHEMA.field("contact_finger").type == pa.list_(pa.int16())
    assert TRIAL_SCHEMA.field("n_contacts").type == pa.int32()
    assert TRIAL_SCHEMA.field("hypothesis_id").type == pa.int64()
    assert empty_table().schema == TRIAL_SCHEMA and empty_table().num_rows == 0


def test_rows_to_table_keeps_values_and_contacts(make_row) -> None:
    rows = [make_row(i) for i in range(8)]
    table = rows_to_table(rows)
    assert table.schema == TRIAL_SCHEMA
    back = table.to_pylist()
    for row, got in zip(rows, back, strict=True):
        assert got["outcome"] == row["outcome"]
        np.testing.assert_allclose(
            np.array(got["contact_pos"]).reshape(-1, 3), row["contact_pos"], rtol=0, atol=0
        )
        assert got["contact_finger"] == row["contact_finger"].tolist()
        assert got["n_contacts"] == row["n_contacts"]


def test_missing_optional_values_become_null() -> None:
    row = {
        "hypothesis_id": 3,
        "object": "mug",
        "gripper": "pg70",
        "preshape": "default",
        "context": "free_float",
        "outcome": "collision",
    }
    got = rows_to_table([row]).to_pylist()[0]
    assert got["pos_x"] is None and got["contact_pos"] is None and got["reason"] is None


def test_unknown_outcome_is_named_with_the_allowed_ones(make_row) -> None:
    with pytest.raises(DatabaseError, match="unknown outcome.*'slipped'") as info:
        rows_to_table([make_row(0), make_row(1, outcome="slipped")])
    assert all(o in str(info.value) for o in OUTCOMES)


@pytest.mark.parametrize("column", REQUIRED_COLUMNS)
def test_missing_required_column_is_named(make_row, column: str) -> None:
    row = make_row(0)
    del row[column]
    with pytest.raises(DatabaseError, match=f"lacks required column '{column}'"):
        rows_to_table([row])


def test_unknown_column_is_named(make_row) -> None:
    with pytest.raises(DatabaseError, match="unknown column.*'pos_xx'"):
        rows_to_table([make_row(0, pos_xx=1.0)])


def test_wrong_type_names_the_column(make_row) -> None:
    with pytest.raises(DatabaseError, match="column 'pos_x' cannot be stored as double"):
        rows_to_table([make_row(0, pos_x="left")])


def test_contact_columns_of_different_lengths_are_refused(make_row) -> None:
    row = make_row(3)  # 3 contacts
    row["contact_force"] = [1.0]
    with pytest.raises(DatabaseError, match="row 0: 'contact_pos' and 'contact_force'"):
        rows_to_table([row])


def test_conform_table_fills_optional_columns_and_casts() -> None:
    table = pa.table(
        {
            "hypothesis_id": pa.array([1, 2], pa.int32()),
            "object": ["a", "a"],
            "gripper": ["g", "g"],
            "preshape": ["p", "p"],
            "context": ["free_float", "table:0"],
            "outcome": ["success", "failure_missed"],
        }
    )
    got = conform_table(table)
    assert got.schema == TRIAL_SCHEMA
    assert got.column("hypothesis_id").to_pylist() == [1, 2]
    assert got.column("seed").null_count == 2


def test_conform_table_missing_required_column_is_named() -> None:
    table = pa.table({"hypothesis_id": [1], "object": ["a"], "gripper": ["g"], "context": ["c"]})
    with pytest.raises(DatabaseError, match="table lacks required column 'preshape'"):
        conform_table(table)


def test_conform_table_null_in_required_column_is_refused(make_row) -> None:
    table = rows_to_table([make_row(0)]).set_column(
        0, "hypothesis_id", pa.array([None], pa.int64())
    )
    with pytest.raises(DatabaseError, match="required column 'hypothesis_id' has 1 null"):
        conform_table(table)


def test_conform_table_unknown_column_is_named(make_row) -> None:
    table = rows_to_table([make_row(0)]).append_column("extra", pa.array([1]))
    with pytest.raises(DatabaseError, match=r"table has unknown column\(s\) \['extra'\]"):
        conform_table(table)


def test_conform_table_uncastable_column_is_named(make_row) -> None:
    table = rows_to_table([make_row(0)])
    table = table.set_column(
        table.schema.get_field_index("pos_x"), "pos_x", pa.array([[1.0]], pa.list_(pa.float64()))
    )
    with pytest.raises(DatabaseError, match="column 'pos_x' of type list<item: double>"):
        conform_table(table)


# The stored type of every column: a change here changes the files every database holds.
STORED_TYPES = {
    "hypothesis_id": "int64", "object": "string", "gripper": "string", "preshape": "string",
    "context": "string", "outcome": "string", "reason": "string",
    **dict.fromkeys(["pos_x", "pos_y", "pos_z", "quat_w", "quat_x", "quat_y", "quat_z",
                     "offset_d", "surface_x", "surface_y", "surface_z"], "double"),
    "contact_pos": "list<item: fixed_size_list<item: double>[3]>",
    "contact_normal": "list<item: fixed_size_list<item: double>[3]>",
    "contact_force": "list<item: double>", "contact_finger": "list<item: int16>",
    "n_contacts": "int32",
    **dict.fromkeys(["finger_opening_cmd", "finger_opening", "disp_close", "disp_lift", "q1",
                     "q2", "q3", "sim_time", "wall_time"], "double"),
    "steps": "int32", "seed": "int64", "parent_id": "int64",
}  # fmt: skip


def test_stored_columns_keep_their_names_order_and_types() -> None:
    assert [(f.name, str(f.type)) for f in TRIAL_SCHEMA] == list(STORED_TYPES.items())
    assert all(f.nullable for f in TRIAL_SCHEMA)


def test_schema_docs_and_column_roles_all_come_from_the_one_table() -> None:
    assert TRIAL_SCHEMA.equals(schema_of(TRIAL_COLUMNS), check_metadata=True)
    assert list(COLUMN_DOCS) == [c.name for c in TRIAL_COLUMNS] == TRIAL_SCHEMA.names
    for column in TRIAL_COLUMNS:
        field = TRIAL_SCHEMA.field(column.name)
        assert field.type == column.type
        assert field.metadata == {b"doc": column.doc.encode()}
        assert COLUMN_DOCS[column.name] == column.doc
    assert REQUIRED_COLUMNS == tuple(c.name for c in TRIAL_COLUMNS if c.required)
    assert CONTACT_COLUMNS == names_of(Origin.CONTACTS) == (
        "contact_pos", "contact_normal", "contact_force", "contact_finger",
    )  # fmt: skip
    assert RESULT_COLUMNS == names_of(Origin.RESULT)
    # Every column comes from exactly one place.
    assert sum(len(names_of(origin)) for origin in Origin) == len(TRIAL_COLUMNS)


def test_a_column_added_to_the_table_is_in_the_schema_with_its_type_and_doc() -> None:
    added = Column("grip_margin", pa.float64(), "force margin before slip, newtons", Origin.RESULT)
    columns = (*TRIAL_COLUMNS, added)
    schema = schema_of(columns)
    assert schema.names == [*TRIAL_SCHEMA.names, "grip_margin"]
    assert schema.field("grip_margin").type == pa.float64()
    assert schema.field("grip_margin").metadata == {b"doc": b"force margin before slip, newtons"}
    assert names_of(Origin.RESULT, columns)[-1] == "grip_margin"


@pytest.mark.parametrize(
    "origin, source, expected",
    [
        ("HYPOTHESIS", None, "expected a source"),
        ("RESULT", ("pos", 0), "expected no source"),
    ],
)
def test_a_column_whose_source_does_not_fit_its_origin_is_refused(origin, source, expected):
    with pytest.raises(DatabaseError, match=f"column 'x' of origin {origin} .*{expected}"):
        Column("x", pa.float64(), "doc", Origin[origin], source=source)

"""Reading a database back: exact round trips, direct pyarrow access, errors, summary counts."""

from __future__ import annotations

import math
import re
import string
import tempfile
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.dataset as ds
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from grasplens.database import (
    OUTCOMES,
    TRIAL_SCHEMA,
    open_run,
    read,
    read_run_config,
    read_table,
    summary,
    write_batch,
)
from grasplens.database.layout import partition_dir
from grasplens.errors import DatabaseError

CONTEXTS = ("free_float", "table:0", "table:1")


@pytest.fixture
def database(tmp_path: Path, config, make_row) -> tuple[Path, list[dict]]:
    open_run(tmp_path, config)
    rows = [make_row(i, context=c) for c in CONTEXTS for i in range(12)]
    # Two batches, written out of order, so the reader's sort is what gives the order.
    write_batch(tmp_path, rows[len(rows) // 2 :])
    write_batch(tmp_path, rows[: len(rows) // 2])
    return tmp_path, rows


def test_round_trip_values_lists_and_partition_names(database) -> None:
    out, rows = database
    frame = read(out)
    assert list(frame.columns) == TRIAL_SCHEMA.names
    assert len(frame) == len(rows)
    assert set(frame["context"]) == set(CONTEXTS)
    expected = sorted(rows, key=lambda r: (r["context"], r["hypothesis_id"]))
    for (_, got), row in zip(frame.iterrows(), expected, strict=True):
        assert (got["object"], got["gripper"], got["preshape"]) == ("mug", "pg70", "default")
        assert (got["context"], got["hypothesis_id"]) == (row["context"], row["hypothesis_id"])
        assert got["outcome"] == row["outcome"]
        assert (got["reason"] if isinstance(got["reason"], str) else None) == row["reason"]
        for name in ("pos_x", "quat_w", "offset_d", "surface_z", "disp_lift", "wall_time"):
            np.testing.assert_allclose(got[name], row[name], rtol=0, atol=0)
        n = row["n_contacts"]
        assert got["n_contacts"] == n and got["seed"] == row["seed"]
        for name in ("contact_pos", "contact_normal"):
            np.testing.assert_allclose(
                np.array([list(p) for p in got[name]]).reshape(n, 3), row[name], rtol=0, atol=0
            )
        np.testing.assert_allclose(got["contact_force"], row["contact_force"], rtol=0, atol=0)
        assert list(got["contact_finger"]) == row["contact_finger"].tolist()


def test_read_is_sorted_by_keys(database) -> None:
    frame = read(database[0], columns=["context", "hypothesis_id"])
    keys = list(zip(frame["context"], frame["hypothesis_id"], strict=True))
    assert keys == sorted(keys)
    assert list(frame.columns) == ["context", "hypothesis_id"]


def test_read_table_has_the_schema(database) -> None:
    table = read_table(database[0])
    assert table.schema.equals(TRIAL_SCHEMA)
    assert table.column("context").type == pa.string()


def test_plain_pyarrow_reads_the_dataset(database) -> None:
    out, rows = database
    dataset = ds.dataset(out / "trials", partitioning="hive")
    table = dataset.to_table()
    assert table.num_rows == len(rows)
    assert set(table.column("context").to_pylist()) == set(CONTEXTS)
    only = dataset.to_table(filter=ds.field("context") == "table:0")
    assert only.num_rows == 12


def test_filters_as_tuples_and_expressions(database) -> None:
    out, _ = database
    by_tuple = read(out, filters=[("context", "=", "table:1"), ("hypothesis_id", "<", 5)])
    assert list(by_tuple["hypothesis_id"]) == [0, 1, 2, 3, 4]
    assert set(by_tuple["context"]) == {"table:1"}
    by_expr = read(out, filters=ds.field("outcome") == "success")
    assert set(by_expr["outcome"]) == {"success"} and len(by_expr) == 2 * len(CONTEXTS)


@settings(max_examples=20, deadline=None)
@given(
    st.text(
        alphabet=st.characters(blacklist_categories=("Cs",), blacklist_characters="\x00"),
        min_size=1,
        max_size=20,
    ).filter(lambda s: s != "__HIVE_DEFAULT_PARTITION__"),
    st.text(alphabet=string.printable, min_size=1, max_size=20),
)
def test_any_name_survives_a_round_trip(obj: str, context: str) -> None:
    row = {
        "hypothesis_id": 1,
        "object": obj,
        "gripper": "pg70",
        "preshape": "default",
        "context": context,
        "outcome": "success",
    }
    with tempfile.TemporaryDirectory() as tmp:
        open_run(tmp, {})
        write_batch(tmp, [row])
        assert partition_dir(tmp, obj, "pg70", context).is_dir()
        got = read(tmp).iloc[0]
        assert (got["object"], got["context"]) == (obj, context)
        # Plain pyarrow, told the partition columns are strings (else it infers "12" as int).
        strings = pa.schema(
            [("object", pa.string()), ("gripper", pa.string()), ("context", pa.string())]
        )
        plain = ds.dataset(
            Path(tmp, "trials"), partitioning=ds.partitioning(strings, flavor="hive")
        )
        got = plain.to_table().to_pylist()[0]
        assert (got["object"], got["context"]) == (obj, context)


def test_read_run_config(database, config) -> None:
    assert read_run_config(database[0]) == config


def test_empty_database_reads_empty(tmp_path: Path, config) -> None:
    open_run(tmp_path, config)
    assert len(read(tmp_path)) == 0
    assert read_table(tmp_path).schema.equals(TRIAL_SCHEMA)
    assert len(summary(tmp_path)) == 0


def test_missing_folder_is_named(tmp_path: Path) -> None:
    with pytest.raises(DatabaseError, match="no grasp database at .*nowhere.*does not exist"):
        read(tmp_path / "nowhere")


def test_file_instead_of_folder_is_refused(tmp_path: Path) -> None:
    (tmp_path / "f").write_text("x")
    with pytest.raises(DatabaseError, match="it is not a folder"):
        read_run_config(tmp_path / "f")


def test_folder_without_run_json_is_not_a_database(tmp_path: Path) -> None:
    with pytest.raises(DatabaseError, match="is not a grasplens database: it has no run.json"):
        summary(tmp_path)


def test_unreadable_run_json_is_named(tmp_path: Path) -> None:
    (tmp_path / "run.json").write_bytes(b"\xff\xfe")
    with pytest.raises(DatabaseError, match="cannot read run configuration .*run.json"):
        read_run_config(tmp_path)


def test_unknown_column_is_named(database) -> None:
    with pytest.raises(DatabaseError, match=r"unknown column\(s\) \['force'\]"):
        read(database[0], columns=["force"])


def test_invalid_filters_are_refused(database) -> None:
    with pytest.raises(DatabaseError, match="invalid filters"):
        read(database[0], filters=[("context",)])


def test_corrupt_file_is_wrapped(database) -> None:
    out, _ = database
    (partition_dir(out, "mug", "pg70", "table:0") / "part-99-00000000.parquet").write_bytes(b"x")
    with pytest.raises(DatabaseError, match="trials"):
        read(out)


def test_a_folder_name_that_is_not_an_encoded_partition_is_named(database) -> None:
    out, _ = database
    # Renamed by hand: '%ff' decodes to a byte that is not UTF-8, so no object name encodes to it.
    (out / "trials" / "object=mug").rename(out / "trials" / "object=%ff")
    expected = f"cannot open trials dataset {str(out / 'trials')!r}: "
    with pytest.raises(DatabaseError, match=re.escape(expected) + ".*%ff.*expected only") as info:
        read(out)
    assert "(object=<name>/gripper=<name>/context=<name>)" in str(info.value)


def test_summary_counts_by_hand(tmp_path: Path, config, make_row) -> None:
    open_run(tmp_path, config)
    outcomes = {
        "free_float": ["success"] * 3 + ["failure_missed", "collision", "object_collision"],
        "table:0": ["success", "failure_dropped", "sim_failure", "collision", "collision"],
        "table:1": ["collision", "object_collision"],
    }
    rows = [
        make_row(i, context=c, outcome=o)
        for c, outs in outcomes.items()
        for i, o in enumerate(outs)
    ]
    write_batch(tmp_path, rows)
    table = summary(tmp_path).set_index("context")
    assert list(table.index) == ["free_float", "table:0", "table:1"]
    free, t0, t1 = table.loc["free_float"], table.loc["table:0"], table.loc["table:1"]
    assert (free["n"], free["n_collision"], free["n_simulated"], free["n_success"]) == (6, 2, 4, 3)
    assert free["success_rate"] == pytest.approx(3 / 4)
    assert free["success_rate_all"] == pytest.approx(3 / 6)
    assert (t0["n"], t0["n_collision"], t0["n_simulated"], t0["n_success"]) == (5, 2, 3, 1)
    assert t0["success_rate"] == pytest.approx(1 / 3)
    assert t0["success_rate_all"] == pytest.approx(1 / 5)
    assert (t0["n_outcome_failure_dropped"], t0["n_outcome_sim_failure"]) == (1, 1)
    assert t0["n_outcome_collision"] == 2 and t0["n_outcome_object_collision"] == 0
    assert t1["n_simulated"] == 0 and math.isnan(t1["success_rate"])
    assert t1["success_rate_all"] == 0.0
    per_outcome = [f"n_outcome_{o}" for o in OUTCOMES]
    assert (table[per_outcome].sum(axis=1) == table["n"]).all()

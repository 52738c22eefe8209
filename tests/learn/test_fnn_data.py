"""The success predictor's table: columns checked at the boundary, names or codes for the object
type, sim failures dropped with a count, the 7:3 stratified split."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from grasplens.errors import GraspLensWarning, LearnError
from grasplens.learn.fnn_data import (
    FNN_FEATURES,
    FNN_LABEL,
    OBJECT_TYPES,
    load_fnn_table,
    object_type_code,
    split_fnn_table,
    synthetic_fnn_table,
)


@pytest.fixture(scope="module")
def table() -> pd.DataFrame:
    return synthetic_fnn_table(200, seed=4)


def test_the_constants_are_the_contracts() -> None:
    assert OBJECT_TYPES == ("handle_smooth", "handle_rough", "no_handle_smooth", "no_handle_rough")
    assert FNN_FEATURES == ("x", "y", "force", "angle", "object_type")
    assert FNN_LABEL == "success"


def test_csv_and_parquet_read_to_the_same_clean_table(table, tmp_path: Path) -> None:
    table.to_csv(tmp_path / "t.csv", index=False)
    table.to_parquet(tmp_path / "t.parquet")
    from_csv = load_fnn_table(tmp_path / "t.csv")
    from_parquet = load_fnn_table(tmp_path / "t.parquet")
    pd.testing.assert_frame_equal(from_csv, from_parquet, check_exact=False, rtol=1e-12)
    assert from_csv["object_type"].dtype == np.int8
    assert from_csv[FNN_LABEL].dtype == bool
    assert list(from_csv.columns[:7]) == [*FNN_FEATURES, FNN_LABEL, "type_name"]
    assert (from_csv["type_name"] == np.asarray(OBJECT_TYPES)[table["object_type"]]).all()


def test_object_types_may_be_names_and_labels_words(table) -> None:
    named = table.assign(
        object_type=np.asarray(OBJECT_TYPES)[table["object_type"]],
        success=np.where(table["success"], "true", "False"),
    )
    clean = load_fnn_table(named)
    assert (clean["object_type"].to_numpy() == table["object_type"].to_numpy()).all()
    assert (clean["success"].to_numpy() == table["success"].to_numpy()).all()


@pytest.mark.parametrize("value, code", [(0, 0), ("3", 3), (2.0, 2), ("no_handle_rough", 3)])
def test_object_type_code_takes_codes_and_names(value, code) -> None:
    assert object_type_code(value) == code


def test_a_misnamed_column_lists_expected_found_and_the_close_match(table) -> None:
    wrong = table.rename(columns={"angle": "Angle", "force": "forces"})
    with pytest.raises(LearnError) as info:
        load_fnn_table(wrong)
    message = str(info.value)
    assert "lacks column(s) force, angle" in message
    assert "expected columns x, y, force, angle, object_type, success" in message
    assert "found x, y, forces, Angle" in message
    assert "'forces' -> 'force'?" in message and "'Angle' -> 'angle'?" in message


def test_a_missing_label_is_named(table) -> None:
    with pytest.raises(LearnError, match="lacks column.s. success"):
        load_fnn_table(table.drop(columns="success"))
    assert "success" not in load_fnn_table(table.drop(columns="success"), label=False)


@pytest.mark.parametrize(
    "column, value, expected",
    [
        ("object_type", 5, "a code 0..3"),
        ("angle", np.nan, "a finite number"),
        ("x", "left", "a finite number"),
        ("success", 2, "true/false or 1/0"),
    ],
)
def test_a_bad_value_names_its_row_and_value(table, column, value, expected) -> None:
    bad = table.astype({column: object})
    bad.loc[7, column] = value
    with pytest.raises(LearnError, match=rf"row 7 has {column} = .*; expected {expected}"):
        load_fnn_table(bad)


def test_values_outside_the_papers_ranges_warn_once_and_are_kept(table) -> None:
    own_units = table.assign(angle=np.degrees(table["angle"]), force=table["force"] * 4.0)
    with pytest.warns(GraspLensWarning) as caught:
        loaded = load_fnn_table(own_units)
    assert len(caught) == 1
    message = str(caught[0].message)
    assert "angle spans" in message and "(the paper: 0 .. 3)" in message
    assert "force spans 4 .. 40 (the paper: 1 .. 10)" in message and "x spans" not in message
    assert loaded["angle"].max() == pytest.approx(own_units["angle"].max())


def test_strict_ranges_name_the_row_outside_the_papers_range(table) -> None:
    bad = table.copy()
    bad.loc[7, "angle"] = 45.0
    with pytest.raises(LearnError, match=r"row 7 has angle = 45.0; expected a value in \[0, 3\]"):
        load_fnn_table(bad, ranges=True)


def test_an_unknown_type_name_suggests_the_close_one() -> None:
    with pytest.raises(LearnError, match="did you mean 'handle_rough'"):
        object_type_code("handle_ruff")


def test_sim_failures_are_dropped_with_a_count(table) -> None:
    outcome = np.where(np.arange(len(table)) < 5, "sim_failure", "success")
    with pytest.warns(GraspLensWarning, match="dropped 5 of 200 rows whose outcome is sim_failure"):
        clean = load_fnn_table(table.assign(outcome=outcome))
    assert len(clean) == 195 and (clean["outcome"] != "sim_failure").all()


def test_no_warning_without_sim_failures(table) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        load_fnn_table(table.assign(outcome="success"))


@pytest.mark.parametrize(
    "name, text, expected",
    [
        ("t.txt", "x", "expected a .csv or .parquet table or a sweep folder"),
        ("missing.csv", None, "cannot read table .*missing.csv"),
        ("bad.parquet", "not parquet", "cannot read table .*bad.parquet"),
    ],
)
def test_unreadable_sources_name_the_file(tmp_path: Path, name, text, expected) -> None:
    if text is not None:
        (tmp_path / name).write_text(text)
    with pytest.raises(LearnError, match=expected):
        load_fnn_table(tmp_path / name)


def test_the_split_is_seven_to_three_stratified_and_seeded(table) -> None:
    clean = load_fnn_table(table)
    train, test = split_fnn_table(clean, seed=1)
    assert (len(train), len(test)) == (140, 60)
    assert abs(train["success"].mean() - test["success"].mean()) < 0.02
    again, _ = split_fnn_table(clean, seed=1)
    assert (train.index == again.index).all()
    assert not (split_fnn_table(clean, seed=2)[0].index == train.index).all()


def test_a_table_with_one_class_cannot_be_split(table) -> None:
    clean = load_fnn_table(table.assign(success=True))
    with pytest.raises(
        LearnError, match="need at least 2 successes and 2 failures, found True: 200"
    ):
        split_fnn_table(clean)

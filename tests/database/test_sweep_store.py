"""Storing and verifying a parameter sweep's samples (no simulation: rows made by hand)."""

from __future__ import annotations

import numpy as np
import pyarrow as pa
import pytest

from grasplens.database import open_run
from grasplens.database.sweep import (
    SAMPLES_DIR,
    SWEEP_KIND,
    SWEEP_SCHEMA,
    read_sweep,
    stored_sample_ids,
    write_samples,
)
from grasplens.errors import DatabaseError, IncompleteDatabaseWarning


def _rows(ids) -> pa.Table:
    ids = np.asarray(ids, dtype=np.int64)
    n = len(ids)
    values = {
        "x": np.full(n, -1.0),
        "y": np.full(n, -1.0),
        "force": np.full(n, 5, dtype=np.int64),
        "angle": np.zeros(n),
        "object_type": (ids % 4).astype(np.int8),
        "success": np.ones(n, dtype=bool),
        "sample_id": ids,
        "type_name": ["handle_smooth"] * n,
        "offset_x_m": np.zeros(n),
        "offset_y_m": np.zeros(n),
        "force_value": np.full(n, 7.0),
        "outcome": ["success"] * n,
        "reason": [None] * n,
    }
    return pa.table({k: pa.array(values[k], type=SWEEP_SCHEMA.field(k).type) for k in values})


@pytest.fixture
def folder(tmp_path):
    out = tmp_path / "sweep"
    open_run(out, {"kind": SWEEP_KIND, "samples": 6}, data_dir=SAMPLES_DIR)
    return out


def test_samples_read_back_sorted_and_complete(folder):
    write_samples(folder, _rows([3, 4, 5]))
    write_samples(folder, _rows([0, 1, 2]))
    table = read_sweep(folder)
    assert list(table.columns) == SWEEP_SCHEMA.names
    np.testing.assert_array_equal(table["sample_id"], np.arange(6))
    np.testing.assert_array_equal(stored_sample_ids(folder), np.arange(6))
    assert not (folder / "trials").exists()  # a sweep has samples/, not trials/


def test_an_incomplete_sweep_warns_with_counts(folder):
    write_samples(folder, _rows([0, 1]))
    with pytest.warns(IncompleteDatabaseWarning, match="holds 2 of 6 planned samples"):
        assert len(read_sweep(folder)) == 2


def test_duplicate_sample_ids_are_refused_by_name(folder):
    write_samples(folder, _rows([0, 1, 2]))
    write_samples(folder, _rows([2, 1]))
    with pytest.raises(DatabaseError, match=r"sample ids 1, 2 more than once"):
        read_sweep(folder)


def test_ids_outside_the_plan_are_refused_by_name(folder):
    write_samples(folder, _rows([0, 1, 2, 3, 4, 5, 9]))
    with pytest.raises(DatabaseError, match=r"sample ids 9 outside its plan \(0 \.\. 5\)"):
        read_sweep(folder)


def test_rows_without_the_sweep_columns_are_refused(folder):
    with pytest.raises(DatabaseError, match="expected .*'sample_id'"):
        write_samples(folder, _rows([0]).drop(["sample_id"]))
    assert write_samples(folder, _rows([])) is None


def test_a_folder_that_is_not_a_sweep_is_refused(tmp_path):
    with pytest.raises(DatabaseError, match="has no run.json"):
        read_sweep(tmp_path)
    open_run(tmp_path / "db", {"objects": ["mug"]})
    with pytest.raises(DatabaseError, match="is not a parameter sweep's run.json"):
        read_sweep(tmp_path / "db")


def test_a_bad_samples_count_is_refused(tmp_path):
    open_run(tmp_path / "s", {"kind": SWEEP_KIND, "samples": "many"}, data_dir=SAMPLES_DIR)
    with pytest.raises(DatabaseError, match="samples='many'"):
        read_sweep(tmp_path / "s")


def test_a_damaged_part_file_is_named(folder):
    path = write_samples(folder, _rows([0, 1, 2]))
    data = bytearray(path.read_bytes())
    data[len(data) // 3] ^= 0xFF
    path.write_bytes(bytes(data))
    with pytest.raises(DatabaseError, match="cannot read the samples"):
        read_sweep(folder)


def test_an_unwritable_samples_folder_is_one_error_naming_the_file(folder):
    (folder / SAMPLES_DIR).rmdir()
    (folder / SAMPLES_DIR).write_text("in the way")  # a file where the folder should be
    with pytest.raises(DatabaseError, match=r"cannot write samples to '.*samples/part-0-"):
        write_samples(folder, _rows([0, 1]))

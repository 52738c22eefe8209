"""Writing a run: run.json and resume checks, atomic Parquet files, stored ids, SIGKILL safety."""

from __future__ import annotations

import json
import os
import random
import re
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pyarrow.dataset as ds
import pytest

from grasplens.database import (
    lock_run,
    open_run,
    read,
    rows_to_table,
    stored_ids,
    verify,
    write_batch,
)
from grasplens.database.layout import TEMP_PREFIX, partition_dir
from grasplens.errors import DatabaseError


def test_open_run_writes_run_json(tmp_path: Path, config) -> None:
    out = tmp_path / "out"
    info = open_run(out, config)
    doc = json.loads((out / "run.json").read_text())
    assert doc["config"] == config
    assert set(doc["versions"]) == {"grasplens", "mujoco", "pyarrow"}
    assert doc["created"] and not info.resumed
    assert (out / "trials").is_dir()
    assert not [p for p in out.iterdir() if p.name.startswith(".")]


def test_same_config_resumes_ignoring_versions_and_time(tmp_path: Path, config) -> None:
    open_run(tmp_path, config)
    doc = json.loads((tmp_path / "run.json").read_text())
    doc["versions"]["mujoco"] = "0.0.1"
    doc["created"] = "1999-01-01T00:00:00+00:00"
    (tmp_path / "run.json").write_text(json.dumps(doc))
    # A tuple reads back from JSON as a list: the same configuration.
    info = open_run(tmp_path, {**config, "contexts": tuple(config["contexts"])})
    assert info.resumed and info.config == config


def test_different_config_is_refused_naming_the_key(tmp_path: Path, config) -> None:
    open_run(tmp_path, config)
    changed = {**config, "seed": 8, "gripper": {"name": "sdh2"}}
    with pytest.raises(DatabaseError) as info:
        open_run(tmp_path, changed)
    message = str(info.value)
    assert "'seed': 7 (stored) != 8 (new)" in message
    assert "'gripper.name': 'pg70' (stored) != 'sdh2' (new)" in message
    assert "'contexts'" not in message
    assert "new --out folder" in message


def test_added_key_is_reported_as_absent(tmp_path: Path, config) -> None:
    open_run(tmp_path, config)
    with pytest.raises(DatabaseError, match="'shake': absent \\(stored\\) != True \\(new\\)"):
        open_run(tmp_path, {**config, "shake": True})


def test_non_empty_folder_without_run_json_is_refused(tmp_path: Path, config) -> None:
    (tmp_path / "notes.txt").write_text("mine")
    with pytest.raises(DatabaseError, match="not empty and has no run.json"):
        open_run(tmp_path, config)


def test_empty_existing_folder_is_accepted(tmp_path: Path, config) -> None:
    assert not open_run(tmp_path, config).resumed


def test_a_start_that_failed_before_run_json_leaves_a_folder_the_next_run_takes(
    tmp_path: Path, config, monkeypatch
) -> None:
    import grasplens.database.writer as writer

    real = writer.write_atomic

    def disk_full(path: Path, data: bytes) -> None:
        if path.name == "run.json":
            raise OSError(28, "No space left on device")
        real(path, data)

    out = tmp_path / "db"
    with monkeypatch.context() as patch:
        patch.setattr(writer, "write_atomic", disk_full)
        with pytest.raises(DatabaseError, match="No space left on device"):
            with lock_run(out):
                open_run(out, config)
    # What the failed start left: the empty ledger and the empty trials folder, no run.json.
    assert sorted(p.name for p in out.iterdir()) == [".lock", "ledger.jsonl", "trials"]
    with lock_run(out):
        assert not open_run(out, config).resumed
    assert (out / "run.json").is_file()


def test_a_non_empty_ledger_or_trials_folder_without_run_json_is_refused(
    tmp_path: Path, config
) -> None:
    (tmp_path / "ledger.jsonl").write_text("mine\n")  # not what a start leaves: a user's file
    with pytest.raises(DatabaseError, match="not empty and has no run.json"):
        open_run(tmp_path, config)
    (tmp_path / "ledger.jsonl").write_text("")
    (tmp_path / "trials" / "x").mkdir(parents=True)
    with pytest.raises(DatabaseError, match="not empty and has no run.json"):
        open_run(tmp_path, config)


def test_start_leftovers_name_the_ledger_and_both_data_folders() -> None:
    from grasplens.database.layout import START_LEFTOVERS, TRIALS_DIR
    from grasplens.database.ledger import LEDGER_FILE
    from grasplens.database.sweep import SAMPLES_DIR

    assert set(START_LEFTOVERS) == {LEDGER_FILE, TRIALS_DIR, SAMPLES_DIR}


def test_out_that_is_a_file_is_refused(tmp_path: Path, config) -> None:
    path = tmp_path / "file"
    path.write_text("x")
    with pytest.raises(DatabaseError, match="exists and is not a folder"):
        open_run(path, config)


def test_out_inside_a_file_cannot_be_created_and_is_named(tmp_path: Path, config) -> None:
    (tmp_path / "notes.txt").write_text("a file, not a folder")
    out = tmp_path / "notes.txt" / "db"
    with pytest.raises(
        DatabaseError,
        match=re.escape(f"cannot create output folder {str(out)!r}: ") + ".*Not a dir",
    ):
        open_run(out, config)


def test_unreadable_run_json_is_refused_naming_it(tmp_path: Path, config) -> None:
    (tmp_path / "run.json").write_text("{not json")
    with pytest.raises(DatabaseError, match="cannot read run configuration .*run.json"):
        open_run(tmp_path, config)


def test_foreign_run_json_is_refused(tmp_path: Path, config) -> None:
    (tmp_path / "run.json").write_text('{"name": "another tool"}')
    with pytest.raises(DatabaseError, match="is not a grasplens run.json"):
        open_run(tmp_path, config)


def test_config_that_is_not_json_is_refused(tmp_path: Path) -> None:
    with pytest.raises(DatabaseError, match="not JSON-serialisable"):
        open_run(tmp_path, {"mesh": object()})


def test_write_batch_without_open_run_is_refused(tmp_path: Path, make_row) -> None:
    with pytest.raises(DatabaseError, match="call open_run"):
        write_batch(tmp_path, [make_row(0)])


def test_one_atomic_file_per_partition(tmp_path: Path, config, make_row) -> None:
    open_run(tmp_path, config)
    rows = [make_row(i, context=c) for c in ("free_float", "table:0") for i in range(5, 9)]
    written = write_batch(tmp_path, rows)
    assert len(written) == 2
    for path in written:
        assert path.name.startswith("part-5-") and path.suffix == ".parquet"
        assert len(path.stem.split("-")[-1]) == 8
    assert (tmp_path / "trials/object=mug/gripper=pg70/context=table%3A0").is_dir()
    assert not list((tmp_path / "trials").rglob(f"{TEMP_PREFIX}*"))
    assert write_batch(tmp_path, []) == []


def test_write_batch_accepts_a_table(tmp_path: Path, config, make_row) -> None:
    open_run(tmp_path, config)
    write_batch(tmp_path, rows_to_table([make_row(i) for i in range(3)]))
    assert stored_ids(tmp_path) == {("mug", "pg70", "default", "table:0"): {0, 1, 2}}


def test_stored_ids_after_two_batches(tmp_path: Path, config, make_row) -> None:
    open_run(tmp_path, config)
    write_batch(tmp_path, [make_row(i, context="free_float") for i in range(4)])
    write_batch(
        tmp_path,
        [make_row(i, context="free_float") for i in range(4, 6)]
        + [make_row(i, context="table:0", preshape="pinch") for i in (10, 12)],
    )
    assert stored_ids(tmp_path) == {
        ("mug", "pg70", "default", "free_float"): set(range(6)),
        ("mug", "pg70", "pinch", "table:0"): {10, 12},
    }


def test_stored_ids_of_a_corrupt_file_name_the_database_and_the_file(
    tmp_path: Path, config, make_row
) -> None:
    open_run(tmp_path, config)
    write_batch(tmp_path, [make_row(i) for i in range(3)])
    corrupt = partition_dir(tmp_path, "mug", "pg70", "table:0") / "part-3-00000000.parquet"
    corrupt.write_bytes(b"not parquet")
    expected = f"cannot read stored ids of {str(tmp_path)!r}: "
    with pytest.raises(DatabaseError, match=re.escape(expected) + ".*part-3-00000000.parquet"):
        stored_ids(tmp_path)


def test_stored_ids_of_a_new_run_is_empty(tmp_path: Path, config) -> None:
    open_run(tmp_path, config)
    assert stored_ids(tmp_path) == {}


@pytest.mark.parametrize(
    ("name", "match"),
    [("", "cannot be a partition value"), ("__HIVE_DEFAULT_PARTITION__", "cannot be a partition")],
)
def test_unusable_partition_names_are_refused(name: str, match: str) -> None:
    with pytest.raises(DatabaseError, match=match):
        partition_dir("out", name, "pg70", "free_float")


def test_too_long_partition_name_is_refused() -> None:
    with pytest.raises(DatabaseError, match="too long for a folder name"):
        partition_dir("out", "mug", "pg70", ":" * 100)


def test_unwritable_partition_is_wrapped(tmp_path: Path, config, make_row) -> None:
    open_run(tmp_path, config)
    # A file where the partition folder should go makes mkdir fail.
    (tmp_path / "trials" / "object=mug").write_text("in the way")
    with pytest.raises(DatabaseError, match="cannot write trials to"):
        write_batch(tmp_path, [make_row(0)])


def test_leftover_temp_file_is_ignored_then_removed(tmp_path: Path, config, make_row) -> None:
    open_run(tmp_path, config)
    write_batch(tmp_path, [make_row(i) for i in range(3)])
    directory = partition_dir(tmp_path, "mug", "pg70", "table:0")
    leftover = directory / f"{TEMP_PREFIX}part-3-deadbeef.parquet"
    leftover.write_bytes(b"PAR1 half a file")  # what a writer killed mid-write leaves
    assert sorted(read(tmp_path)["hypothesis_id"]) == [0, 1, 2]
    assert ds.dataset(tmp_path / "trials", partitioning="hive").count_rows() == 3
    assert open_run(tmp_path, config).resumed
    assert not leftover.exists()


_CHILD = textwrap.dedent(
    """
    import sys
    from grasplens.database import open_run, write_batch

    out, size = sys.argv[1], int(sys.argv[2])
    open_run(out, {"seed": 0})
    batch = 0
    while True:
        rows = [
            {
                "hypothesis_id": batch * size + i, "object": "mug", "gripper": "pg70",
                "preshape": "default", "context": context, "outcome": "success",
                "contact_pos": [[0.0, 0.0, float(i)]] * 3, "contact_force": [1.0] * 3,
                "n_contacts": 3,
            }
            for context in ("free_float", "table:0")
            for i in range(size)
        ]
        write_batch(out, rows)
        if batch == 0:
            print("ready", flush=True)
        batch += 1
    """
)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_sigkill_leaves_only_complete_batches(tmp_path: Path, seed: int) -> None:
    size = 40
    child = subprocess.Popen(
        [sys.executable, "-c", _CHILD, str(tmp_path), str(size)],
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        assert child.stdout is not None
        assert child.stdout.readline().strip() == "ready"
        time.sleep(random.Random(seed).uniform(0.0, 0.3))
    finally:
        os.kill(child.pid, signal.SIGKILL)
        child.wait(timeout=10)
    assert child.returncode == -signal.SIGKILL

    table = ds.dataset(tmp_path / "trials", partitioning="hive").to_table()
    assert table.num_rows >= 2 * size
    ids = stored_ids(tmp_path)
    for context in ("free_float", "table:0"):
        stored = ids[("mug", "pg70", "default", context)]
        n_batches = len(stored) // size
        # Batches are written in order, so a partition holds batches 0..k-1, each whole.
        assert stored == set(range(n_batches * size)), context
    contacts = read(tmp_path, columns=["contact_pos", "n_contacts"])
    assert (contacts["n_contacts"] == 3).all()
    assert all(len(c) == 3 for c in contacts["contact_pos"])
    open_run(tmp_path, {"seed": 0})  # resumes and clears what the kill left half-written
    assert not list((tmp_path / "trials").rglob(f"{TEMP_PREFIX}*"))
    # ...and settles the ledger: a part renamed but not yet recorded (or a torn last line) is
    # ledgered now; every part is committed once, none lost, none duplicated.
    report = verify(tmp_path)
    assert report.status == "complete" and report.duplicate_rows == 0
    assert report.lost_files == report.foreign_files == report.unledgered_files == ()
    assert report.committed_files == len(list((tmp_path / "trials").rglob("part-*.parquet")))

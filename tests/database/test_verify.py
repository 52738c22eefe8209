"""A database that checks itself: duplicates, rows outside the plan, completeness, corrupt and
stray files, as `verify` reports them and as every reader refuses or flags them."""

from __future__ import annotations

import io
import json
import random
import re
import shutil
import warnings
from pathlib import Path

import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from grasplens.database import (
    open_run,
    read,
    read_run_plan,
    read_table,
    stored_ids,
    summary,
    verify,
    write_batch,
)
from grasplens.database.layout import TEMP_PREFIX, partition_dir
from grasplens.database.ledger import with_run_id
from grasplens.errors import DatabaseError, IncompleteDatabaseWarning

CONTEXTS = ["free_float", "table:0"]
N = 10
PLAN = {
    "objects": ["mug"],
    "gripper": "pg70",
    "preshapes": ["default"],
    "contexts": CONTEXTS,
    "hypotheses": N,
    "hypothesis_ids": None,
}
ADVICE = "run `grasplens db verify "


@pytest.fixture
def complete(tmp_path: Path, config, make_row) -> Path:
    """A database holding exactly its plan: 2 contexts x 10 ids, in 2 batches."""
    open_run(tmp_path, config, plan=PLAN)
    write_batch(tmp_path, [make_row(i, context=c) for c in CONTEXTS for i in range(5)])
    write_batch(tmp_path, [make_row(i, context=c) for c in CONTEXTS for i in range(5, N)])
    return tmp_path


def _part(out: Path, context: str = "table:0") -> Path:
    return sorted(partition_dir(out, "mug", "pg70", context).glob("part-*.parquet"))[0]


def _relative(out: Path, path: Path) -> str:
    return str(path.relative_to(out))


# ------------------------------------------------------------------------------------ clean runs
def test_a_complete_database_verifies_and_reads_without_warning(complete: Path) -> None:
    report = verify(complete)
    assert report.ok and report.complete
    assert (report.planned, report.stored_rows, report.complete_rows) == (20, 20, 20)
    assert [(p.context, p.files, p.rows) for p in report.partitions] == [
        ("free_float", 2, 10),
        ("table:0", 2, 10),
    ]
    assert all(p.bytes > 0 for p in report.partitions)
    text = report.to_text()
    assert "complete: 20 of 20 planned trials" in text
    assert "integrity: 4 of 4 part file(s) read (page checksums, schema)" in text
    assert f"ledger: 4 committed part file(s) of run {report.run_id} (sha256 checked)" in text
    assert text.endswith(
        "\nOK\nstatus: complete: 20 of 20 planned trials stored, in the 4 part file(s) the run "
        "committed"
    )
    assert (report.status, report.exit_code, report.ledger) == ("complete", 0, "ok")
    doc = json.loads(json.dumps(report.to_dict()))
    assert doc["ok"] and doc["complete"] and doc["errors"] == []
    assert doc["partitions"][0]["rows"] == 10
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert len(read(complete)) == 20
        assert summary(complete)["n"].tolist() == [10, 10]


def test_plan_is_stored_and_read_back(complete: Path) -> None:
    assert read_run_plan(complete) == PLAN
    assert json.loads((complete / "run.json").read_text())["plan"] == PLAN
    assert open_run(complete, {"seed": 7, "contexts": CONTEXTS, "gripper": {"name": "pg70"}},
                    plan={**PLAN, "contexts": tuple(CONTEXTS)}).plan == PLAN  # fmt: skip


def test_resume_with_another_plan_is_refused_naming_the_key(complete: Path, config) -> None:
    with pytest.raises(DatabaseError) as info:
        open_run(complete, config, plan={**PLAN, "contexts": ["table:0"], "hypotheses": 20})
    message = str(info.value)
    assert "holds a run with a different plan" in message
    assert "'plan.contexts': ['free_float', 'table:0'] (stored) != ['table:0'] (new)" in message
    assert "'plan.hypotheses': 10 (stored) != 20 (new)" in message
    assert "'plan.gripper'" not in message and "choose a new --out folder" in message


def test_an_older_run_json_without_a_plan_gets_one_on_resume(tmp_path: Path, config) -> None:
    open_run(tmp_path, config)
    assert read_run_plan(tmp_path) is None
    assert open_run(tmp_path, config, plan=PLAN).plan == PLAN
    assert read_run_plan(tmp_path) == PLAN
    assert open_run(tmp_path, config).plan == PLAN  # a caller without a plan compares nothing


@pytest.mark.parametrize(
    ("change", "match"),
    [
        ({"gripper": None}, "plan key 'gripper' is None; expected a gripper name"),
        ({"hypotheses": -1}, "plan key 'hypotheses' is -1; expected a non-negative integer"),
        ({"hypothesis_ids": [1, "2"]}, "plan key 'hypothesis_ids' is .*; expected null or a list"),
        ({"objects": "mug"}, "plan key 'objects' is 'mug'; expected a list of object names"),
    ],
)
def test_a_malformed_plan_is_refused_naming_the_key(
    tmp_path: Path, config, change: dict, match: str
) -> None:
    with pytest.raises(DatabaseError, match="open_run: " + match):
        open_run(tmp_path, config, plan={**PLAN, **change})


def test_a_plan_without_a_key_is_refused(tmp_path: Path, config) -> None:
    plan = {k: v for k, v in PLAN.items() if k != "contexts"}
    with pytest.raises(DatabaseError, match="open_run: the plan lacks 'contexts'; expected"):
        open_run(tmp_path, config, plan=plan)


def test_a_malformed_plan_in_run_json_is_named_by_readers(complete: Path) -> None:
    doc = json.loads((complete / "run.json").read_text())
    doc["plan"]["contexts"] = "table:0"
    (complete / "run.json").write_text(json.dumps(doc))
    expected = re.escape(f"{str(complete / 'run.json')!r}: plan key 'contexts' is 'table:0'")
    for reader in (read_run_plan, read, verify):
        with pytest.raises(DatabaseError, match=expected):
            reader(complete)


def test_a_plan_with_listed_ids_counts_those_ids(tmp_path: Path, config, make_row) -> None:
    plan = {**PLAN, "contexts": ["table:0"], "hypotheses": 3, "hypothesis_ids": [4, 9, 30]}
    open_run(tmp_path, config, plan=plan)
    write_batch(tmp_path, [make_row(i) for i in (4, 9, 30)])
    assert verify(tmp_path).ok and verify(tmp_path).complete
    write_batch(tmp_path, [make_row(5)])
    report = verify(tmp_path)
    assert report.outside_rows == 1
    assert "hypothesis ids 5..5 are not all planned (3 listed ids)" in report.outside_examples[0]


# ------------------------------------------------------------------------------------ duplicates
def test_a_copied_part_file_is_a_duplicate_naming_both_files(complete: Path) -> None:
    original = _part(complete)
    copy = original.with_name("part-0-copy0000.parquet")
    shutil.copy(original, copy)
    report = verify(complete)
    assert not report.ok and report.complete  # every planned key is there, some twice
    assert (report.duplicate_keys, report.duplicate_rows) == (5, 5)
    assert report.duplicate_examples[0] == ("mug", "pg70", "default", "table:0", 0)
    assert set(report.duplicate_files) == {_relative(complete, original), _relative(complete, copy)}
    assert report.stored_rows == 25 and report.complete_rows == 20
    error = report.errors()[0]
    assert error.startswith("duplicates: 5 (object, gripper, preshape, context, hypothesis_id)")
    assert "first mug/pg70/default/table:0/0" in error and "delete the copied part files" in error
    for reader in (read, read_table, summary):
        with pytest.raises(DatabaseError) as info:
            reader(complete)
        message = str(info.value)
        assert message.startswith(f"{str(complete)!r} fails verification: duplicates: 5 ")
        assert _relative(complete, copy) in message and ADVICE + f"{complete}`" in message
    # A filtered read is refused too: the database as a whole is wrong.
    with pytest.raises(DatabaseError, match="duplicates"):
        read(complete, filters=[("context", "=", "free_float")])
    assert len(read(complete, verify=False)) == 25  # the escape hatch


def test_two_writers_at_once_no_plan_still_finds_duplicates(tmp_path: Path, config, make_row):
    open_run(tmp_path, config)  # an older run.json: no plan
    rows = [make_row(i) for i in range(4)]
    write_batch(tmp_path, rows)
    write_batch(tmp_path, rows)  # what two simulates on one folder did before the lock
    report = verify(tmp_path)
    assert not report.plan_recorded and report.planned is None and report.complete
    assert report.duplicate_rows == 4 and len(report.duplicate_files) == 2
    assert (
        "plan: no plan recorded (older run.json): only duplicates and file integrity checked"
        in report.to_text()
    )
    with pytest.raises(DatabaseError, match="fails verification: duplicates: 4 "):
        read(tmp_path)
    # Resume only needs the sets of stored ids: it keeps working.
    assert stored_ids(tmp_path) == {("mug", "pg70", "default", "table:0"): {0, 1, 2, 3}}


def test_a_database_without_a_plan_and_without_problems_reads_silently(
    tmp_path: Path, config, make_row
) -> None:
    open_run(tmp_path, config)
    write_batch(tmp_path, [make_row(i) for i in range(4)])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert len(read(tmp_path)) == 4
    assert verify(tmp_path).ok


# -------------------------------------------------------------------------------- outside the plan
def test_a_backup_folder_is_outside_the_plan(complete: Path) -> None:
    trials = complete / "trials"
    shutil.copytree(trials / "object=mug", trials / "object=mug.bak")
    report = verify(complete)
    assert report.outside_rows == 20 and report.duplicate_rows == 0
    assert all(f.startswith("trials/object=mug.bak/") for f in report.outside_files)
    assert len(report.outside_files) == 4
    assert report.outside_examples[0].startswith("mug.bak/pg70/default/")
    assert "object 'mug.bak' is not one of ['mug']" in report.outside_examples[0]
    with pytest.raises(DatabaseError, match=r"outside the plan: 20 row\(s\) .*object=mug\.bak"):
        summary(complete)


def test_another_seeds_part_and_another_gripper_are_outside_the_plan(
    complete: Path, make_row
) -> None:
    write_batch(complete, [make_row(i) for i in range(N, N + 3)])  # a bigger run's ids
    write_batch(complete, [make_row(0, gripper="sdh2")])
    report = verify(complete)
    assert report.outside_rows == 4
    text = " | ".join(report.outside_examples)
    assert "mug/pg70/default/table:0: 3 row(s), hypothesis ids 10..12 are not all planned" in text
    assert "(0..9)" in text
    assert "gripper 'sdh2' is not 'pg70'" in text
    assert any(f.startswith("trials/object=mug/gripper=sdh2/") for f in report.outside_files)


# ------------------------------------------------------------------------------------ incomplete
def test_an_incomplete_database_reads_with_a_warning(tmp_path: Path, config, make_row) -> None:
    open_run(tmp_path, config, plan=PLAN)
    write_batch(tmp_path, [make_row(i, context=c) for c in CONTEXTS for i in range(7)])
    expected = (
        f"{str(tmp_path)!r} is incomplete: 14 of 20 planned trials stored; rerun the same "
        f"`grasplens simulate` command with --out {tmp_path} to finish"
    )
    for reader in (read, summary, read_table):
        with pytest.warns(IncompleteDatabaseWarning) as record:
            assert reader(tmp_path) is not None
        assert [str(w.message) for w in record] == [expected]
    with pytest.warns(IncompleteDatabaseWarning):  # also when the read is filtered
        assert len(read(tmp_path, filters=[("context", "=", "table:0")])) == 7
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert len(read(tmp_path, verify=False)) == 14
    report = verify(tmp_path)
    assert report.ok and not report.complete
    assert report.incomplete_message() == expected
    assert report.missing_examples == (
        "mug/pg70/default/free_float: 7 of 10",
        "mug/pg70/default/table:0: 7 of 10",
    )
    assert "incomplete: 14 of 20 planned trials stored; rerun the same" in report.to_text()


# ------------------------------------------------------------------------ corrupt and stray files
def test_a_file_with_other_columns_is_foreign_or_corrupt_by_its_identity(complete: Path) -> None:
    folder = partition_dir(complete, "mug", "pg70", "table:0")
    shown = "trials/object=mug/gripper=pg70/context=table%3A0/part-0-foreign0.parquet"
    table = pa.table({"hypothesis_id": ["0"], "preshape": ["default"]})
    pq.write_table(table, folder / "part-0-foreign0.parquet")
    report = verify(complete)  # no run identity: not this run's, whatever it holds
    assert report.status == "foreign" and report.corrupt_files == ()
    assert report.foreign_files == ((shown, f"it carries no run identity (this run is "
                                             f"{report.run_id})"),)  # fmt: skip
    with pytest.raises(DatabaseError, match="fails verification: foreign: 1 part file.*foreign0"):
        read(complete)
    # The same columns under this run's identity: a part of this run that is not a trial table.
    pq.write_table(with_run_id(table, report.run_id), folder / "part-0-foreign0.parquet")
    report = verify(complete)
    assert report.status == "damaged" and report.unledgered_files == (shown,)
    assert report.corrupt_files == ((shown, "column 'hypothesis_id' is string, expected int64"),)
    assert "corrupt: part file 'trials/object=mug/" in report.errors()[0]
    # The read casts the strings to ids, but the file is still named and refused.
    with pytest.raises(DatabaseError, match="fails verification: corrupt: part file .*foreign0"):
        read(complete)


def test_a_file_that_is_not_parquet_is_named(complete: Path) -> None:
    bad = partition_dir(complete, "mug", "pg70", "free_float") / "part-9-trunc000.parquet"
    bad.write_bytes(_part(complete).read_bytes()[:100])  # cut short
    report = verify(complete)
    assert [p for p, _ in report.corrupt_files] == [_relative(complete, bad)]
    assert report.stored_rows == 20
    expected = re.escape(f"{str(complete)!r} fails verification: corrupt: part file ")
    with pytest.raises(DatabaseError, match=expected + ".*part-9-trunc000.parquet.*delete it"):
        read(complete)


def test_stray_files_are_listed_and_refused_hidden_ones_only_listed(complete: Path) -> None:
    trials = complete / "trials"
    (trials / "notes.txt").write_text("my notes")
    nested = partition_dir(complete, "mug", "pg70", "table:0") / "old"
    nested.mkdir()
    shutil.copy(_part(complete), nested / "part-0-aaaaaaaa.parquet")
    leftover = partition_dir(complete, "mug", "pg70", "table:0") / f"{TEMP_PREFIX}part-3-x.parquet"
    leftover.write_bytes(b"half")
    report = verify(complete)
    assert report.stray_files == (
        "trials/notes.txt",
        "trials/object=mug/gripper=pg70/context=table%3A0/old/part-0-aaaaaaaa.parquet",
    )
    assert report.hidden_files == (_relative(complete, leftover),)
    assert report.duplicate_rows == 0 and not report.ok
    assert "stray: 'trials/notes.txt', " in report.errors()[0]
    with pytest.raises(DatabaseError) as info:
        read(complete)
    message = str(info.value)
    assert "2 file(s) in trials/ are not part files" in message
    assert "'trials/notes.txt'" in message and "move them out of trials/" in message
    (trials / "notes.txt").unlink()
    shutil.rmtree(nested)
    assert verify(complete).ok  # a hidden temp file alone is fine
    assert len(read(complete)) == 20


def test_verify_of_a_folder_that_is_not_a_database(tmp_path: Path) -> None:
    with pytest.raises(DatabaseError, match="no grasp database at .*expected a folder with run"):
        verify(tmp_path)


# ------------------------------------------------------------------------------ page checksums
def _page_ranges(data: bytes) -> list[tuple[int, int]]:
    """Byte ranges of every column chunk (its pages) in a Parquet file."""
    meta = pq.ParquetFile(io.BytesIO(data)).metadata
    ranges = []
    for g in range(meta.num_row_groups):
        for c in range(meta.num_columns):
            col = meta.row_group(g).column(c)
            start = col.dictionary_page_offset if col.has_dictionary_page else col.data_page_offset
            ranges.append((start, start + col.total_compressed_size))
    return ranges


def test_a_flipped_bit_is_an_error_naming_the_file_never_a_changed_value(
    tmp_path: Path, config, make_row
) -> None:
    open_run(tmp_path, config)
    written = write_batch(tmp_path, [make_row(i) for i in range(200)])
    [path] = written
    original = read_table(tmp_path)
    data = path.read_bytes()
    shown = _relative(tmp_path, path)
    rng = random.Random(0)
    ranges = _page_ranges(data)
    outcomes = {"error": 0, "same": 0}
    for _ in range(40):
        start, end = rng.choice(ranges)
        offset, bit = rng.randrange(start, end), rng.randrange(8)
        flipped = bytearray(data)
        flipped[offset] ^= 1 << bit
        path.write_bytes(bytes(flipped))
        try:
            got = read_table(tmp_path)
        except DatabaseError as exc:
            assert shown in str(exc), str(exc)
            # The ledger's sha256 no longer matches: a committed part changed, so it is lost.
            report = verify(tmp_path)
            assert report.status == "lost" and shown in dict(report.lost_files)
            assert "changed since it was committed (sha256 " in dict(report.lost_files)[shown]
            outcomes["error"] += 1
            continue
        assert got.equals(original), f"bit {bit} of byte {offset} changed values silently"
        outcomes["same"] += 1
    path.write_bytes(data)
    assert outcomes["error"] >= 20  # most flips hit page data, which the checksums cover
    assert read_table(tmp_path).equals(original)


def test_an_incomplete_neighbourhood_database_names_robustness(tmp_path: Path, make_row) -> None:
    open_run(tmp_path, {"seed": 0, "neighbourhood": {"parents": [3], "k": 4}}, plan=PLAN)
    with pytest.warns(IncompleteDatabaseWarning, match="rerun the same `grasplens robustness`"):
        read(tmp_path)
    assert "`grasplens robustness` command" in verify(tmp_path).incomplete_message()

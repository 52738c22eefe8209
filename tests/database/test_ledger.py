"""A database that knows what it committed: the run identity in every part file, the ledger of
committed parts, and what verify, the readers and a resume make of a part that is lost, changed,
another run's, not yet ledgered or damaged, each with its own status and exit code."""

from __future__ import annotations

import json
import shutil
import warnings
from pathlib import Path

import pyarrow.parquet as pq
import pytest

from grasplens.cli import main
from grasplens.database import open_run, read, read_table, stored_ids, summary, verify, write_batch
from grasplens.database.layout import partition_dir
from grasplens.database.ledger import LEDGER_FILE, RUN_ID_KEY, file_sha256, read_ledger
from grasplens.database.sweep import SAMPLES_DIR, read_sweep, write_samples
from grasplens.database.verify_report import EXIT_CODES
from grasplens.errors import DatabaseError, GraspLensWarning, IncompleteDatabaseWarning
from grasplens.runner import RunConfig

CONTEXTS = ["free_float", "table:0"]
N = 6
PLAN = {
    "objects": ["mug"],
    "gripper": "pg70",
    "preshapes": ["default"],
    "contexts": CONTEXTS,
    "hypotheses": N,
    "hypothesis_ids": None,
}
READERS = (read, read_table, summary)


def _config(seed: int = 7) -> dict:
    """A whole run configuration (the CLI's verify also checks run.json's configuration)."""
    return RunConfig(objects=("mug",), contexts=tuple(CONTEXTS), hypotheses=N, seed=seed).to_dict()


def _write(out: Path, config, make_row, ids=range(N), seed: int = 7) -> Path:
    open_run(out, _config(seed), plan=PLAN)
    for context in CONTEXTS:  # one part file per context
        write_batch(out, [make_row(i, context=context, seed=seed) for i in ids])
    return out


@pytest.fixture
def complete(tmp_path: Path, config, make_row) -> Path:
    return _write(tmp_path / "db", config, make_row)


def _parts(out: Path, context: str = "table:0") -> list[Path]:
    return sorted(partition_dir(out, "mug", "pg70", context).glob("part-*.parquet"))


def _shown(out: Path, path: Path) -> str:
    return path.relative_to(out).as_posix()


def _verify_cli(capsys, out: Path) -> tuple[int, dict, str]:
    capsys.readouterr()
    code = main(["db", "verify", str(out), "--json", "--no-progress"])
    captured = capsys.readouterr()
    return code, json.loads(captured.out), captured.err


def _refused_by_every_reader(out: Path, *fragments: str) -> None:
    for reader in READERS:
        with pytest.raises(DatabaseError) as info:
            reader(out)
        message = str(info.value)
        assert "\n" not in message and message.startswith(f"{str(out)!r} fails verification: ")
        for fragment in fragments:
            assert fragment in message, (fragment, message)
        assert f"run `grasplens db verify {out}`" in message


# ----------------------------------------------------------------------------- what is recorded
def test_every_part_file_carries_the_run_identity_and_is_ledgered(complete: Path) -> None:
    run_id = json.loads((complete / "run.json").read_text())["run_id"]
    assert len(run_id) == 32 and int(run_id, 16) >= 0
    parts = sorted((complete / "trials").rglob("part-*.parquet"))
    assert len(parts) == 2
    lines = [json.loads(line) for line in (complete / LEDGER_FILE).read_text().splitlines()]
    assert [line["part"] for line in sorted(lines, key=lambda x: x["part"])] == [
        _shown(complete, p) for p in parts
    ]
    for line in lines:
        path = complete / line["part"]
        assert pq.read_schema(path).metadata[RUN_ID_KEY] == run_id.encode()
        assert line["run"] == run_id and line["rows"] == N
        assert (line["bytes"], line["sha256"]) == (path.stat().st_size, file_sha256(path))
    # The identity does not change what a reader returns.
    assert len(read(complete)) == 2 * N


def test_a_batch_ledgers_its_parts_in_one_append_also_when_a_later_part_fails(
    monkeypatch, tmp_path, config, make_row
) -> None:
    import grasplens.database.writer as writer

    out = tmp_path / "db"
    open_run(out, _config(), plan=PLAN)
    appends = []
    real_append, real_commit = writer.append_entries, writer._commit_part
    monkeypatch.setattr(writer, "append_entries", lambda *a: appends.append(a) or real_append(*a))
    write_batch(out, [make_row(i, context=c) for c in CONTEXTS for i in range(2)])
    assert [len(records) for _, records, _ in appends] == [2]  # one append, both parts

    def second_fails(out, directory, *args):
        if "free_float" in str(directory):
            raise DatabaseError("disk full")
        return real_commit(out, directory, *args)

    monkeypatch.setattr(writer, "_commit_part", second_fails)
    rows = [make_row(i, context=c) for c in ("table:0", "free_float") for i in range(2, 4)]
    with pytest.raises(DatabaseError, match="disk full"):
        write_batch(out, rows)
    assert len(appends) == 2 and [r["part"] for r in appends[1][1]] == [
        _shown(out, p) for p in _parts(out) if p.name.startswith("part-2-")
    ]
    assert verify(out).unledgered_files == ()


def test_a_second_run_has_another_identity(tmp_path: Path, config, make_row) -> None:
    a = _write(tmp_path / "a", config, make_row)
    b = _write(tmp_path / "b", config, make_row)
    assert verify(a).run_id != verify(b).run_id


def test_a_sweep_folder_is_ledgered_and_its_reader_refuses_a_lost_part(tmp_path: Path) -> None:
    import pyarrow as pa

    from grasplens.database.sweep import SWEEP_KIND, SWEEP_SCHEMA

    open_run(tmp_path, {"kind": SWEEP_KIND, "samples": 4, "seed": 0})
    row = {"x": 0.0, "y": 0.0, "force": 1, "angle": 0.0, "object_type": 0, "success": True,
           "type_name": "box", "offset_x_m": 0.0, "offset_y_m": 0.0, "force_value": 1.0,
           "outcome": "success", "reason": None}  # fmt: skip
    for first in (0, 2):
        rows = [{**row, "sample_id": i} for i in (first, first + 1)]
        write_samples(tmp_path, pa.Table.from_pylist(rows, schema=SWEEP_SCHEMA))
    assert len(read_sweep(tmp_path)) == 4
    ledger = read_ledger(tmp_path, json.loads((tmp_path / "run.json").read_text())["run_id"])
    assert sorted(ledger.entries) == sorted(
        p.relative_to(tmp_path).as_posix() for p in (tmp_path / SAMPLES_DIR).glob("*.parquet")
    )
    gone = sorted((tmp_path / SAMPLES_DIR).glob("part-2-*.parquet"))[0]
    gone.unlink()
    with pytest.raises(DatabaseError, match=r"fails verification: lost: 1 committed part file"):
        read_sweep(tmp_path)


# ------------------------------------------------------------------------------- each status
def test_complete_is_exit_0(capsys, complete: Path) -> None:
    code, doc, err = _verify_cli(capsys, complete)
    assert (code, doc["status"], doc["exit_code"], err) == (0, "complete", 0, "")
    assert doc["lost_files"] == doc["foreign_files"] == doc["unledgered_files"] == []
    assert doc["committed_files"] == 2 and doc["ledger"] == "ok"


def test_unfinished_is_exit_3_and_a_resume_finishes_it(capsys, tmp_path, config, make_row):
    out = _write(tmp_path / "db", config, make_row, ids=range(4))
    code, doc, err = _verify_cli(capsys, out)
    assert (code, doc["status"]) == (3, "unfinished")
    assert doc["status_line"].startswith("unfinished: 8 of 12 planned trials stored; rerun")
    assert err.startswith(f"warning: {str(out)!r} is unfinished: 8 of 12")
    _write(out, config, make_row, ids=range(4, N))
    assert _verify_cli(capsys, out)[0] == 0


def test_a_deleted_part_is_lost_exit_4_and_refused_by_every_reader(capsys, complete):
    [gone] = _parts(complete)
    gone.unlink()
    report = verify(complete)
    assert report.status == "lost" and report.exit_code == EXIT_CODES["lost"] == 4
    assert report.lost_files == ((_shown(complete, gone), f"missing (committed with {N} rows)"),)
    assert report.complete_rows == N  # its rows are gone, but that is not "unfinished"
    code, doc, err = _verify_cli(capsys, complete)
    assert (code, doc["status"]) == (4, "lost")
    assert doc["lost_files"] == [{"path": _shown(complete, gone), "reason": "missing (committed "
                                  f"with {N} rows)"}]  # fmt: skip
    [line] = err.splitlines()
    assert line.startswith(f"error: {str(complete)!r} is lost: 1 committed part file(s) missing")
    assert _shown(complete, gone) in line and "restore them from a backup" in line
    _refused_by_every_reader(complete, "lost: 1 committed part file(s)", _shown(complete, gone),
                             "restore them from a backup")  # fmt: skip
    assert len(read(complete, verify=False)) == N  # the escape hatch, as for damaged data


def test_a_changed_part_is_lost_by_its_sha256(capsys, complete: Path, make_row) -> None:
    [part] = _parts(complete)
    table = pq.read_table(part)
    outcome = table.column("outcome").to_pylist()
    outcome[0] = "success" if outcome[0] != "success" else "failure_missed"
    import pyarrow as pa

    changed = table.set_column(table.schema.get_field_index("outcome"), "outcome",
                               pa.array(outcome, pa.string()))  # fmt: skip
    pq.write_table(changed, part)  # same run identity, other bytes
    report = verify(complete)
    assert report.status == "lost"
    [(path, how)] = report.lost_files
    assert path == _shown(complete, part) and how.startswith("changed since it was committed")
    assert _verify_cli(capsys, complete)[0] == 4
    _refused_by_every_reader(complete, "lost: ", _shown(complete, part))


def test_another_runs_part_is_foreign_exit_5(capsys, tmp_path, config, make_row) -> None:
    ours = _write(tmp_path / "ours", config, make_row, ids=range(N))
    theirs = _write(tmp_path / "theirs", config, make_row, ids=range(N, N + 2), seed=8)
    [their_part] = _parts(theirs)
    copy = partition_dir(ours, "mug", "pg70", "table:0") / their_part.name
    shutil.copy(their_part, copy)
    report = verify(ours)
    assert report.status == "foreign" and report.exit_code == 5
    assert report.foreign_files == (
        (_shown(ours, copy), f"written by run {verify(theirs).run_id}, not this run "
                             f"({report.run_id})"),
    )  # fmt: skip
    assert report.stored_rows == 2 * N  # its rows are counted nowhere
    code, doc, err = _verify_cli(capsys, ours)
    assert (code, doc["status"], len(doc["foreign_files"])) == (5, "foreign", 1)
    assert err.startswith(f"error: {str(ours)!r} is foreign: 1 part file(s) not written by this")
    _refused_by_every_reader(ours, "foreign: 1 part file(s) not written by this run",
                             _shown(ours, copy), "move them out of trials/")  # fmt: skip


def test_a_context_replaced_by_another_seeds_run_is_lost_and_foreign(tmp_path, config, make_row):
    # The case: a context's parts replaced by those of a seed-8 run of the same plan.
    ours = _write(tmp_path / "ours", config, make_row)
    theirs = _write(tmp_path / "theirs", config, make_row, seed=8)
    folder = partition_dir(ours, "mug", "pg70", "table:0")
    shutil.rmtree(folder)
    shutil.copytree(partition_dir(theirs, "mug", "pg70", "table:0"), folder)
    report = verify(ours)
    assert report.status == "lost" and len(report.lost_files) == len(report.foreign_files) == 1
    assert report.complete_rows == N and report.duplicate_rows == 0
    assert any(line.startswith("foreign: ") for line in report.errors())
    _refused_by_every_reader(ours, "lost: ")
    with pytest.raises(DatabaseError, match="not written by this run"):
        open_run(ours, _config(), plan=PLAN)  # nor resumed over


def test_a_part_without_identity_in_a_run_with_one_is_foreign(complete: Path) -> None:
    [part] = _parts(complete)
    table = pq.read_table(part).replace_schema_metadata(None)
    stranger = part.with_name("part-0-stranger.parquet")
    pq.write_table(table, stranger)
    report = verify(complete)
    assert report.status == "foreign"
    assert report.foreign_files[0][1].startswith("it carries no run identity")


def test_a_stray_file_or_a_copied_part_is_damaged_exit_6(capsys, complete: Path) -> None:
    [part] = _parts(complete)
    shutil.copy(part, part.with_name("part-0-copy0000.parquet"))  # this run's identity, twice
    report = verify(complete)
    assert report.status == "damaged" and report.exit_code == 6 and report.duplicate_rows == N
    assert report.unledgered_files == (_shown(complete, part.with_name("part-0-copy0000.parquet")),)
    assert _verify_cli(capsys, complete)[0] == 6
    with pytest.raises(DatabaseError, match="repeats trials stored in"):
        open_run(complete, _config(), plan=PLAN)


@pytest.mark.parametrize(
    ("ledger", "problem"),
    [
        (None, f"{LEDGER_FILE} is missing"),
        (b'{"part": 3}\n', f"{LEDGER_FILE} line 1 is not a ledger entry of this run"),
        (b"\xff\xfe garbage\n", f"{LEDGER_FILE} line 1 is not a ledger entry of this run"),
        (b"[" * 50_000 + b"\n", f"{LEDGER_FILE} line 1 is not a ledger entry of this run"),
    ],
    ids=["missing", "not-an-entry", "not-utf8", "nested-deep"],
)
def test_a_missing_or_garbled_ledger_is_damaged(capsys, complete, ledger, problem) -> None:
    path = complete / LEDGER_FILE
    if ledger is None:
        path.unlink()
    else:
        path.write_bytes(ledger)
    report = verify(complete)
    assert (report.status, report.ledger_problem.startswith(problem)) == ("damaged", True)
    assert report.errors()[0].startswith(f"ledger: {problem}")
    code, doc, err = _verify_cli(capsys, complete)
    assert (code, doc["status"], doc["ledger"]) == (6, "damaged", report.ledger)
    _refused_by_every_reader(complete, f"ledger: {problem}")


def test_lost_comes_first_when_several_problems_meet(complete: Path) -> None:
    parts = _parts(complete) + _parts(complete, "free_float")
    parts[0].unlink()
    (complete / "trials" / "notes.txt").write_text("stray")
    report = verify(complete)
    assert report.status == "lost" and "and 1 more problem(s)" in report.status_line()


# --------------------------------------------------------------- a kill between rename and ledger
def _crash_before_the_ledger(monkeypatch) -> None:
    import grasplens.database.writer as writer

    def killed(*args, **kwargs):
        raise KeyboardInterrupt  # the process dies after the rename, before its ledger line

    monkeypatch.setattr(writer, "append_entries", killed)


def test_a_part_the_ledger_lacks_is_unfinished_then_ledgered_by_the_resume(
    monkeypatch, tmp_path, config, make_row
) -> None:
    out = _write(tmp_path / "db", config, make_row, ids=range(3))
    with monkeypatch.context() as patch:
        _crash_before_the_ledger(patch)
        with pytest.raises(KeyboardInterrupt):
            write_batch(out, [make_row(i, context="table:0") for i in range(3, N)])
    [late] = [p for p in _parts(out) if p.name.startswith("part-3-")]
    report = verify(out)
    assert report.status == "unfinished" and report.unledgered_files == (_shown(out, late),)
    with pytest.warns(IncompleteDatabaseWarning, match="is incomplete: 9 of 12"):
        read(out)
    resumed = open_run(out, _config(), plan=PLAN)  # ledgers it: nothing redone
    assert resumed.resumed
    assert stored_ids(out)[("mug", "pg70", "default", "table:0")] == set(range(N))
    report = verify(out)
    assert report.unledgered_files == () and report.committed_files == 3
    write_batch(out, [make_row(i, context="free_float") for i in range(3, N)])
    assert verify(out).status == "complete"


def test_an_unledgered_part_of_a_complete_run_warns_once_then_resume_settles_it(
    monkeypatch, tmp_path, config, make_row
) -> None:
    out = tmp_path / "db"
    open_run(out, _config(), plan=PLAN)
    write_batch(out, [make_row(i, context="free_float") for i in range(N)])
    with monkeypatch.context() as patch:
        _crash_before_the_ledger(patch)
        with pytest.raises(KeyboardInterrupt):
            write_batch(out, [make_row(i, context="table:0") for i in range(N)])
    assert (
        verify(out)
        .status_line()
        .startswith("unfinished: 1 part file(s) of this run are not in ledger.jsonl yet")
    )
    with pytest.warns(IncompleteDatabaseWarning, match="1 part file.s. of this run are not in"):
        assert len(read(out)) == 2 * N
    open_run(out, _config(), plan=PLAN)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert len(read(out)) == 2 * N
    assert verify(out).status == "complete"


def test_a_torn_last_ledger_line_is_ignored_then_cut_by_the_resume(complete, config) -> None:
    path = complete / LEDGER_FILE
    lines = path.read_bytes().splitlines(keepends=True)
    path.write_bytes(lines[0] + lines[1][:40])  # a kill in the middle of the second append
    report = verify(complete)
    assert report.status == "unfinished" and len(report.unledgered_files) == 1
    open_run(complete, _config(), plan=PLAN)
    assert path.read_bytes().endswith(b"\n") and len(path.read_bytes().splitlines()) == 2
    assert verify(complete).status == "complete"


def test_a_resume_forgets_a_lost_part_and_simulates_its_trials_again(complete, config, make_row):
    [gone] = _parts(complete)
    gone.unlink()
    with pytest.warns(GraspLensWarning, match=r"1 committed part file\(s\) are missing .*6 trials"):
        open_run(complete, _config(), plan=PLAN)
    assert ("mug", "pg70", "default", "table:0") not in stored_ids(complete)
    assert verify(complete).status == "unfinished"
    write_batch(complete, [make_row(i, context="table:0") for i in range(N)])
    assert verify(complete).status == "complete"
    # The lost file coming back now would store its trials twice: refused by name.
    shutil.copy(_parts(complete)[0], gone)
    with pytest.raises(DatabaseError, match="was missing at an earlier resume"):
        open_run(complete, _config(), plan=PLAN)


def test_a_resume_refuses_a_committed_part_that_changed_size(complete, config) -> None:
    [part] = _parts(complete)
    part.write_bytes(part.read_bytes() + b"\0")
    with pytest.raises(DatabaseError) as info:
        open_run(complete, _config(), plan=PLAN)
    message = str(info.value)
    assert message.startswith(f"cannot resume {str(complete)!r}: committed part file ")
    assert _shown(complete, part) in message and "changed since it was written" in message


def test_a_resume_names_an_unreadable_part_beside_one_it_would_ledger(
    monkeypatch, complete, make_row
) -> None:
    with monkeypatch.context() as patch:
        _crash_before_the_ledger(patch)
        with pytest.raises(KeyboardInterrupt):
            write_batch(complete, [make_row(i, context="table:0") for i in range(N, N + 2)])
    [committed] = [p for p in _parts(complete) if p.name.startswith("part-0-")]
    data = committed.read_bytes()
    committed.write_bytes(data[:-4] + b"XXXX")  # same size: its footer's magic overwritten
    with pytest.raises(DatabaseError) as info:
        open_run(complete, _config(), plan=PLAN)
    message = str(info.value)
    assert message.startswith(f"cannot resume {str(complete)!r}: part file ")
    assert _shown(complete, committed) in message and "cannot be read" in message


def test_a_resume_refuses_a_damaged_ledger(complete, config) -> None:
    (complete / LEDGER_FILE).write_text("not json\n")
    with pytest.raises(DatabaseError, match=f"cannot resume .*{LEDGER_FILE} line 1 .*restore"):
        open_run(complete, _config(), plan=PLAN)


def test_a_resume_makes_a_missing_ledger_anew_with_a_warning(complete, config) -> None:
    (complete / LEDGER_FILE).unlink()
    with pytest.warns(GraspLensWarning, match="had no ledger.jsonl; it is made anew"):
        open_run(complete, _config(), plan=PLAN)
    assert verify(complete).status == "complete"


# ----------------------------------------------------------------- databases from before ledgers
def test_a_database_written_before_run_identities_verifies_as_before(tmp_path, config, make_row):
    out = tmp_path / "old"
    open_run(out, config, plan=PLAN)
    doc = json.loads((out / "run.json").read_text())
    del doc["run_id"]  # what an older grasplens wrote: no identity, no ledger
    (out / "run.json").write_text(json.dumps(doc))
    (out / LEDGER_FILE).unlink()
    for context in CONTEXTS:
        write_batch(out, [make_row(i, context=context) for i in range(N)])
    assert not (out / LEDGER_FILE).exists()
    assert all(RUN_ID_KEY not in (pq.read_schema(p).metadata or {})
               for p in (out / "trials").rglob("*.parquet"))  # fmt: skip
    report = verify(out)
    assert (report.status, report.ledger, report.run_id) == ("complete", "none", None)
    assert "ledger: none (run.json of an older grasplens" in report.to_text()
    assert report.status_line().endswith("(no ledger: lost or replaced part files cannot be told)")
    _parts(out)[0].unlink()  # without a ledger a lost part reads as unfinished, as before
    assert verify(out).status == "unfinished"
    assert open_run(out, config, plan=PLAN).run_id is None  # a resume starts no ledger
    assert not (out / LEDGER_FILE).exists()


def test_a_part_committed_while_a_reader_lists_the_files_is_not_lost(
    monkeypatch, tmp_path, config, make_row
) -> None:
    # A run writing while `db summary` reads: a part lands between the reader's listing of the
    # part files and its reading of the ledger. It is not in the listing, so it must not be
    # judged against a ledger read after it landed.
    import grasplens.database.reader as reader

    out = _write(tmp_path / "db", config, make_row, ids=range(3))
    listed = reader.trials_dataset

    def listing_then_a_commit(*args, **kwargs):
        dataset = listed(*args, **kwargs)
        write_batch(out, [make_row(i, context="table:0") for i in range(3, N)])
        return dataset

    monkeypatch.setattr(reader, "trials_dataset", listing_then_a_commit)
    with pytest.warns(IncompleteDatabaseWarning, match="is incomplete: 6 of 12"):
        assert len(read_table(out)) == 6


def test_a_ledger_line_longer_than_any_entry_is_damage_read_no_further(complete) -> None:
    import grasplens.database.ledger as ledger_module

    run_id = json.loads((complete / "run.json").read_text())["run_id"]
    lines = len((complete / LEDGER_FILE).read_bytes().splitlines())
    with (complete / LEDGER_FILE).open("ab") as file:
        file.write(b"[" * (ledger_module._MAX_LINE + 10) + b"\n")
    ledger = read_ledger(complete, run_id)
    assert ledger.state == "damaged"
    assert f"line {lines + 1} is longer than {ledger_module._MAX_LINE:,} bytes" in ledger.problem


def test_a_run_json_larger_than_any_run_writes_is_refused_unread(tmp_path, monkeypatch) -> None:
    import grasplens.database.layout as layout

    monkeypatch.setattr(layout, "MAX_RUN_FILE_BYTES", 100)
    path = tmp_path / "run.json"
    path.write_text(json.dumps({"format": "grasplens-run", "config": {}, "pad": "x" * 200}))
    with pytest.raises(DatabaseError, match=r"is 2\d\d bytes; expected at most 100 "
                       r"\(MAX_RUN_FILE_BYTES\)"):  # fmt: skip
        layout.read_run_file(path)

"""``grasplens db verify`` and the one-line warning of every command that reads an incomplete
database; the databases are written with the database API (no simulation)."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from grasplens.database import open_run, write_batch
from grasplens.database.layout import partition_dir
from grasplens.runner import RunConfig
from tests.cli_run import run

PLAN = {
    "objects": ["mug"],
    "gripper": "parallel_jaw",
    "preshapes": ["c0"],
    "contexts": ["table:0"],
    "hypotheses": 8,
    "hypothesis_ids": None,
}


def _database(out: Path, ids: range) -> Path:
    config = RunConfig(objects=("mug",), contexts=("table:0",), hypotheses=8).to_dict()
    open_run(out, config, plan=PLAN)
    rows = [
        {"hypothesis_id": i, "object": "mug", "gripper": "parallel_jaw", "preshape": "c0",
         "context": "table:0", "outcome": "success" if i % 2 else "failure_dropped"}
        for i in ids
    ]  # fmt: skip
    write_batch(out, rows)
    return out


def test_db_verify_help_has_examples(capsys) -> None:
    code, out, _ = run(capsys, ["db", "verify", "--help"])
    assert code == 0
    assert "Usage: grasplens db verify" in out and "grasplens db verify mug-db --json" in out
    assert "grasplens db verify mug-db" in run(capsys, ["db", "--help"])[1]


def test_db_verify_of_a_clean_database(capsys, tmp_path: Path) -> None:
    out = _database(tmp_path / "db", range(8))
    code, text, err = run(capsys, ["db", "verify", str(out), "--no-progress"])
    assert (code, err) == (0, "")
    assert "part files: 1 in 1 partition(s), 8 rows" in text
    assert "object=mug gripper=parallel_jaw context=table:0: 1 file(s), 8 rows" in text
    assert "complete: 8 of 8 planned trials" in text
    assert text.strip().splitlines()[-2:] == [
        "OK",
        "status: complete: 8 of 8 planned trials stored, in the 1 part file(s) the run committed",
    ]
    code, text, err = run(capsys, ["db", "verify", str(out), "--json"])
    doc = json.loads(text)
    assert code == 0 and doc["ok"] and doc["stored_rows"] == 8 and doc["planned"] == 8
    assert (doc["status"], doc["exit_code"], doc["ledger"], doc["committed_files"]) == (
        "complete",
        0,
        "ok",
        1,
    )
    assert doc["status_line"].startswith("complete: 8 of 8 planned trials stored")
    assert doc["run_id"] == json.loads((out / "run.json").read_text())["run_id"]
    assert err == ""  # a database this small shows no progress bar: nothing to wait for


def test_db_verify_help_documents_every_exit_code(capsys) -> None:
    _, out, _ = run(capsys, ["db", "verify", "--help"])
    text = " ".join(out.split())
    for line in ("0 complete:", "3 unfinished:", "4 lost:", "5 foreign:", "6 damaged:",
                 "1 OUT is not a grasp database", "--progress / --no-progress"):  # fmt: skip
        assert line in text, line


def test_db_verify_of_an_incomplete_database_exits_3_with_one_warning_line(capsys, tmp_path):
    out = _database(tmp_path / "db", range(5))
    code, text, err = run(capsys, ["db", "verify", str(out), "--no-progress"])
    tail = (
        "5 of 8 planned trials stored; rerun the same `grasplens simulate` command "
        f"with --out {out} to finish"
    )
    assert code == 3
    assert err.splitlines() == [f"warning: {str(out)!r} is unfinished: {tail}"]
    assert f"incomplete: {tail}" in text and f"status: unfinished: {tail}" in text
    assert "mug/parallel_jaw/c0/table:0: 5 of 8" in text
    code, text, _ = run(capsys, ["db", "verify", str(out), "--json", "--no-progress"])
    doc = json.loads(text)
    assert (code, doc["status"], doc["exit_code"], doc["ok"]) == (3, "unfinished", 3, True)


def test_db_verify_of_duplicates_exits_6_naming_the_files(capsys, tmp_path: Path) -> None:
    out = _database(tmp_path / "db", range(8))
    [part] = partition_dir(out, "mug", "parallel_jaw", "table:0").glob("part-*.parquet")
    shutil.copy(part, part.with_name("part-0-copy0000.parquet"))
    code, text, err = run(capsys, ["db", "verify", str(out), "--no-progress"])
    assert code == 6
    assert "error: duplicates: 8 (object, gripper, preshape, context, hypothesis_id)" in text
    assert "part-0-copy0000.parquet" in text and "1 problem(s) found" in text
    [line] = err.splitlines()
    assert line.startswith(f"error: {str(out)!r} is damaged: duplicates: 8 (object, gripper")
    assert "part-0-copy0000.parquet" in line
    code, text, _ = run(capsys, ["db", "verify", str(out), "--json", "--no-progress"])
    doc = json.loads(text)
    assert code == 6 and doc["duplicate_rows"] == 8 and doc["status"] == "damaged"
    # And every command that reads it refuses it in one line.
    code, _, err = run(capsys, ["db", "summary", str(out)])
    assert code == 1 and len(err.strip().splitlines()) == 1
    assert "fails verification: duplicates" in err and f"grasplens db verify {out}`" in err


def test_db_verify_of_a_folder_that_is_not_a_database(capsys, tmp_path: Path) -> None:
    code, _, err = run(capsys, ["db", "verify", str(tmp_path / "nowhere")])
    assert code == 1 and err.startswith("error: no grasp database at ")


def test_db_summary_of_an_incomplete_database_warns_once_on_stderr(capsys, tmp_path) -> None:
    out = _database(tmp_path / "db", range(5))
    code, text, err = run(capsys, ["db", "summary", str(out)])
    assert code == 0 and "table:0" in text
    assert err.splitlines() == [
        f"warning: {str(out)!r} is incomplete: 5 of 8 planned trials stored; rerun the same "
        f"`grasplens simulate` command with --out {out} to finish"
    ]


@pytest.mark.parametrize("argv", [["transfer", "{out}", "--source", "table:0"],
                                  ["report", "{out}", "--html", "{tmp}/r.html"]])  # fmt: skip
def test_commands_that_read_print_the_incomplete_warning_once(capsys, tmp_path, argv) -> None:
    out = _database(tmp_path / "db", range(5))
    argv = [a.format(out=out, tmp=tmp_path) for a in argv]
    _, _, err = run(capsys, argv)
    warnings = [line for line in err.splitlines() if line.startswith("warning: ")]
    assert warnings == [
        f"warning: {str(out)!r} is incomplete: 5 of 8 planned trials stored; rerun the same "
        f"`grasplens simulate` command with --out {out} to finish"
    ]


def test_db_verify_names_a_missing_configuration_key_in_one_line(capsys, tmp_path: Path) -> None:
    out = _database(tmp_path / "db", range(8))
    doc = json.loads((out / "run.json").read_text())
    del doc["config"]["sim"]
    (out / "run.json").write_text(json.dumps(doc))
    code, text, err = run(capsys, ["db", "verify", str(out), "--no-progress"])
    assert code == 1 and "complete: 8 of 8 planned trials" in text
    name = str(out / "run.json")
    assert err == f"error: {name!r}: run configuration has no 'sim'; expected every RunConfig key\n"


@pytest.mark.parametrize(
    "argv",
    [
        ["transfer", "{out}", "--metrics"],
        ["robustness", "{out}", "--ids", "1", "--out", "{out}-nb"],
    ],
)
def test_commands_that_use_the_configuration_name_a_wrong_key_in_one_line(capsys, tmp_path, argv):
    out = _database(tmp_path / "db", range(8))
    doc = json.loads((out / "run.json").read_text())
    doc["config"]["hypotheses"] = "8"
    (out / "run.json").write_text(json.dumps(doc))
    code, _, err = run(capsys, [a.format(out=out) for a in argv])
    assert code == 1
    assert err.splitlines() == [
        f"error: {str(out / 'run.json')!r}: run configuration key 'hypotheses' is '8' (str); "
        "expected int"
    ]


@pytest.mark.parametrize("command", [["train", "{out}", "--features", "q1,q2", "--out", "{out}-m"],
                                     ["demo", "--out", "{out}-demo"]])  # fmt: skip
def test_a_seed_beyond_scikit_learns_range_is_a_usage_error_before_any_work(
    capsys, tmp_path, command
):
    out = _database(tmp_path / "db", range(8))
    argv = [a.format(out=out) for a in command] + ["--seed", str(2**32)]
    code, _, err = run(capsys, argv)
    assert code == 2
    assert err.splitlines() == [
        "error: Invalid value for '--seed': 4294967296 is not in the range 0<=x<=4294967295."
    ]
    assert not Path(f"{out}-m").exists() and not Path(f"{out}-demo").exists()


def test_db_summary_prints_an_undefined_rate_as_n_a(capsys, tmp_path: Path) -> None:
    from grasplens._numbers import UNDEFINED

    out = tmp_path / "db"
    config = RunConfig(objects=("mug",), contexts=("table:0",), hypotheses=8).to_dict()
    open_run(out, config, plan=PLAN)
    rows = [{"hypothesis_id": i, "object": "mug", "gripper": "parallel_jaw", "preshape": "c0",
             "context": "table:0", "outcome": "collision"} for i in range(8)]  # fmt: skip
    write_batch(out, rows)  # nothing was simulated: a success rate of no trials
    code, text, err = run(capsys, ["db", "summary", str(out)])
    assert (code, err) == (0, "")
    [row] = [line.split() for line in text.splitlines() if "table:0" in line]
    assert row[-2:] == [UNDEFINED, "0.0%"] and "-" not in row
    code, text, _ = run(capsys, ["db", "summary", str(out), "--json"])
    assert json.loads(text)[0]["success_rate"] is None

"""``grasplens robustness``: the renamed options (--context, --neighbours; the old --in and --k
still work, with a note), parents checked against the database, undefined values as n/a."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from grasplens._numbers import UNDEFINED
from grasplens.cli import main
from tests.cli_run import run


@pytest.fixture(scope="module")
def db(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("robustness") / "sphere-db"
    argv = ["simulate", "sphere:0.02", "--context", "free_float", "--context", "table:0",
            "--hypotheses", "16", "--workers", "1", "--no-progress", "--out", str(out)]  # fmt: skip
    assert main(argv) == 0
    return out


def test_old_spellings_give_the_same_run_with_a_note_each(capsys, db, tmp_path):
    common = ["--successes", "2", "--workers", "1", "--no-progress", "--json"]
    new = ["robustness", str(db), "--context", "free_float", "--neighbours", "3", *common,
           "--out", str(tmp_path / "new")]  # fmt: skip
    old = ["robustness", str(db), "--in", "free_float", "--k", "3", *common,
           "--out", str(tmp_path / "old")]  # fmt: skip
    code, out_new, err_new = run(capsys, new)
    assert code == 0, err_new
    assert "note:" not in err_new
    code, out_old, err_old = run(capsys, old)
    assert code == 0, err_old
    assert "note: --in is now --context" in err_old.splitlines()
    assert "note: --k is now --neighbours" in err_old.splitlines()
    assert json.loads(out_old) == json.loads(out_new)
    assert all(row["n"] == 3 for row in json.loads(out_new)["per_parent"])


def test_old_and_new_spelling_together_are_refused(capsys, db, tmp_path):
    argv = ["robustness", str(db), "--successes", "1", "--in", "free_float", "--context",
            "table:0", "--out", str(tmp_path / "nb")]  # fmt: skip
    code, _, err = run(capsys, argv)
    assert code == 2
    assert err.strip() == "error: --in and --context are one option; give --context only"
    assert not (tmp_path / "nb").exists()


def test_a_parent_not_in_the_database_is_refused_before_simulating(capsys, db, tmp_path):
    argv = ["robustness", str(db), "--ids", "3,99999999", "--out", str(tmp_path / "nb")]
    code, _, err = run(capsys, argv)
    assert code == 2
    assert "'3,99999999' names hypothesis 99999999, which" in err
    assert "(it holds hypothesis ids 0 to 15)" in err
    assert not (tmp_path / "nb").exists()


def test_an_undefined_robustness_prints_as_n_a(capsys, db, tmp_path):
    # The first free-floating success's neighbours all collide with the table there: its
    # robustness on the table, and so the mean, is undefined, and nothing pairs for a transfer.
    argv = ["robustness", str(db), "--successes", "1", "--neighbours", "4", "--workers", "1",
            "--no-progress", "--out", str(tmp_path / "nb")]  # fmt: skip
    code, out, err = run(capsys, argv)
    assert code == 0, err
    rows = {line.split()[3]: line.split() for line in out.splitlines()[2:4]}
    assert rows["table:0"][-2:] == ["0", UNDEFINED]  # no parent counted, mean undefined
    assert float(rows["free_float"][-1]) > 0
    assert "NaN" not in out and "nan" not in out
    assert "none: no parent has a defined robustness in free_float and another" in out
    code, out, _ = run(capsys, [*argv, "--json"])
    per_context = {r["context"]: r for r in json.loads(out)["per_context"]}
    assert per_context["table:0"]["mean_robustness"] is None


def test_the_help_bounds_are_the_configurations():
    from grasplens.cli import simulate as cli_simulate
    from grasplens.runner import config

    assert cli_simulate.MAX_NEIGHBOURS == config.MAX_NEIGHBOURS
    assert cli_simulate.MAX_TRANSLATION == config.MAX_TRANSLATION
    assert cli_simulate.MAX_ROTATION == pytest.approx(config.MAX_ROTATION, abs=1e-15)

"""``grasplens report``: ``--out DIR`` like every other command (the old ``--html FILE`` still
works, with a note), a progress bar that advances step by step, a refused unknown ``--source``,
and a page that names grippers, preshapes and papers as a person reads them."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from grasplens.report import write_simulation_report
from tests.cli_run import run
from tests.report.conftest import make_database


@pytest.fixture(scope="module")
def database(tmp_path_factory) -> Path:
    return make_database(tmp_path_factory.mktemp("cli-report") / "box-db", preshapes=("c0",))


def test_out_is_a_folder_that_gets_report_html(capsys, database, tmp_path):
    out = tmp_path / "new" / "folder"
    code, stdout, err = run(capsys, ["report", str(database), "--out", str(out), "--no-progress"])
    assert code == 0, err
    assert stdout.strip() == f"report: {out / 'report.html'}"
    assert err == ""  # nothing but the bar, and --no-progress turns it off
    html = (out / "report.html").read_text(encoding="utf-8")
    assert "Transfer between contexts" in html
    # What a person reads: the jaw's preshape by label, papers by short name (the run's raw
    # configuration, folded away in the header, keeps the stored names).
    shown = re.sub(
        r"<details>.*?</details>|data:image/png;base64,[^\"]*", "", html, flags=re.DOTALL
    )
    assert "box · parallel jaw, fully open" in shown and "c0" not in shown
    assert "Context transfer of grasp databases" in html and "seed 00" not in html.lower()


def test_the_old_html_file_still_works_with_a_one_line_note(capsys, database, tmp_path):
    path = tmp_path / "old.html"
    code, stdout, err = run(capsys, ["report", str(database), "--html", str(path), "--no-progress"])
    assert code == 0, err
    assert path.is_file() and stdout.strip() == f"report: {path}"
    (note,) = err.strip().splitlines()
    assert note.startswith("note: --html FILE is now --out DIR") and str(path) in note


def test_html_and_out_together_are_refused(capsys, database, tmp_path):
    code, _, err = run(capsys, ["report", str(database), "--html", str(tmp_path / "a.html"),
                                "--out", str(tmp_path / "b")])  # fmt: skip
    assert code != 0 and err.count("\n") == 1 and "give --out DIR only" in err
    assert not (tmp_path / "a.html").exists() and not (tmp_path / "b").exists()


def test_help_shows_out_and_progress_but_not_the_old_option(capsys):
    code, out, _ = run(capsys, ["report", "--help"])
    assert code == 0
    assert "--out" in out and "--progress / --no-progress" in out and "--html" not in out


def test_the_progress_bar_counts_every_step_to_the_end(capsys, database, tmp_path):
    calls: list[tuple[int, int]] = []
    write_simulation_report(database, tmp_path / "r.html", load_object_meshes=False,
                            progress=lambda done, total: calls.append((done, total)))  # fmt: skip
    done = [d for d, _ in calls]
    assert done[0] == 0 and done == sorted(done)  # it starts at 0 and only moves forward
    # summary, meshes, one figure (one object, gripper and preshape), transfer, the file
    assert calls[-1] == (5, 5)
    assert len(set(done)) == 6  # every step is seen, not only the end
    code, _, err = run(capsys, ["report", str(database), "--out", str(tmp_path / "o"),
                                "--progress"])  # fmt: skip
    assert code == 0 and "report" in err and "5/5" in err


def test_an_unknown_source_is_refused_before_anything_is_written(capsys, database, tmp_path):
    code, _, err = run(capsys, ["report", str(database), "--source", "table:7",
                                "--out", str(tmp_path / "o")])  # fmt: skip
    assert code != 0 and "'table:7' is not a context" in err
    assert "expected one of free_float, table:0, table:1" in err  # names, not a Python list
    assert not (tmp_path / "o").exists()

"""``grasplens reproduce``: a paper named by its slug or short name, the old internal id still
accepted with a one-line note, and nothing a user reads names the project's paper files."""

from __future__ import annotations

import json
import re

import pytest

from grasplens.cli import main
from grasplens.cli.reproduce import EXPERIMENTS
from grasplens.report.papers import PAPERS, find_paper

#: What a user must not read: the project's file names of the papers.
PAPER_FILE_NAME = re.compile(r"\bseed[\s_-]*0\d\d\b|shared/seeds", re.IGNORECASE)


def test_a_paper_is_found_by_slug_short_name_or_old_key():
    assert find_paper("context-transfer") == ("seed001", False)
    assert find_paper("  Context transfer of GRASP databases ") == ("seed001", False)
    assert find_paper("seed001") == ("seed001", True)
    assert find_paper("transfer") is None and find_paper("") is None
    slugs = [p.slug for p in PAPERS.values()]
    assert len(set(slugs)) == len(slugs) and all(
        re.fullmatch(r"[a-z]+(-[a-z]+)*", s) for s in slugs
    )


def test_help_lists_the_slugs_and_no_paper_file_name(capsys):
    assert main(["reproduce", "--help"]) == 0
    out = capsys.readouterr().out
    for key in EXPERIMENTS:
        assert PAPERS[key].slug in out and PAPERS[key].short in out
    assert not PAPER_FILE_NAME.search(out), PAPER_FILE_NAME.search(out)


def test_the_old_id_still_runs_with_a_note(capsys, tmp_path):
    out = tmp_path / "cup"
    argv = ["reproduce", "seed001", "--object", "cup=mug", "--hypotheses", "2", "--workers", "1",
            "--no-progress", "--out", str(out)]  # fmt: skip
    code = main(argv)
    captured = capsys.readouterr()
    assert code == 0, captured.err
    notes = [line for line in captured.err.splitlines() if line.startswith("note: ")]
    assert notes == ["note: 'seed001' is now called 'context-transfer'"]
    # What a user reads: the output, the JSON and the report page.
    report = (out / "report.html").read_text(encoding="utf-8")
    shown = re.sub(r"data:image/png;base64,[^\"]*", "", report)
    data = json.loads((out / "context-transfer.json").read_text(encoding="utf-8"))
    said = "\n".join(line for line in captured.err.splitlines() if line not in notes)
    for text in (captured.out, said, shown, json.dumps(data["paper"])):
        assert not PAPER_FILE_NAME.search(text), PAPER_FILE_NAME.search(text)
    assert "Context transfer of grasp databases" in captured.out
    assert "<title>grasplens: Context transfer of grasp databases, reproduced</title>" in report
    assert not (out / "seed001.json").exists()


@pytest.mark.parametrize("name", ["context-transfer", "Context transfer of grasp databases"])
def test_the_new_names_are_taken_without_a_note(capsys, tmp_path, name):
    # A bad object ends the run after the paper is accepted: no note, one error line.
    code = main(["reproduce", name, "--object", "cup=nosuch", "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code != 0 and len(err) == 1 and "nosuch" in err[0]

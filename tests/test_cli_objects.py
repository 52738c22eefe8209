"""``grasplens objects``: what a user reads names the papers by their short names."""

from __future__ import annotations

import json

from grasplens.cli import main
from grasplens.report.papers import PAPERS


def test_objects_list_names_the_paper_of_the_planar_shapes_not_its_note(capsys) -> None:
    assert main(["objects", "list"]) == 0
    text = capsys.readouterr().out
    star = next(line for line in text.splitlines() if line.strip().startswith("star "))
    assert PAPERS["seed000"].short in star
    assert "seed 0" not in text.lower() and "seed0" not in text.lower()
    assert main(["objects", "list", "--json"]) == 0
    document = json.loads(capsys.readouterr().out)
    assert PAPERS["seed000"].short in document["builtin"]["triangle"]

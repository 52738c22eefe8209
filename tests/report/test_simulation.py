"""The simulation report: one offline HTML file with the hand-computed rates and figures."""

from __future__ import annotations

import re
from pathlib import Path

import pandas as pd
import pytest

from grasplens.database import open_run, summary
from grasplens.errors import DatabaseError
from grasplens.report import simulation_sections, success_table, write_simulation_report

from .conftest import CONTEXTS, GRIPPER, OBJECT, PRESHAPE, make_database

EVIL = "<script>alert(1)</script>"


@pytest.fixture(scope="module")
def report(database: Path, tmp_path_factory: pytest.TempPathFactory) -> str:
    path = tmp_path_factory.mktemp("report") / "report.html"
    assert write_simulation_report(database, path, title="box report") == path
    return path.read_text(encoding="utf-8")


def test_report_is_self_contained(report: str) -> None:
    assert not re.search(r"""(src|href)\s*=\s*["']?\s*(https?:)?//""", report)
    sources = re.findall(r'src="([^"]*)"', report)
    assert len(sources) == 3  # the bar chart, one Fig. 7 figure and the MCC heat-map
    assert all(s.startswith("data:image/png;base64,") for s in sources)
    assert "<script" not in report.lower()


def test_report_shows_every_context_and_the_hand_computed_rates(report: str) -> None:
    for context in CONTEXTS:
        assert f"<th>{context}</th>" in report
    assert "66.7 % / 60.0 %" in report  # free_float: 6 / 9 simulated, 6 / 10 all
    assert "25.0 % / 20.0 %" in report  # table:0: 2 / 8, 2 / 10
    assert "0.0 % / 0.0 %" in report  # table:1
    assert "6 / 9 / 10" in report and "2 / 8 / 10" in report


def test_report_meta_lists_the_run_configuration(report: str, database: Path) -> None:
    assert "<title>box report</title>" in report
    assert "grasplens version" in report and "generated" in report
    assert "seed 3 · 10 hypotheses · contexts free_float, table:0, table:1" in report
    assert str(database) in report


def test_report_draws_the_object_mesh_from_the_run_configuration(report: str) -> None:
    assert "grey: the object mesh" in report
    assert 'class="note"' not in report


def test_success_table_has_rows_object_context_and_columns_gripper_preshape(
    database: Path,
) -> None:
    table = success_table(summary(database), contexts=["table:1", "free_float", "table:0"])
    assert list(table.index) == [(OBJECT, "table:1"), (OBJECT, "free_float"), (OBJECT, "table:0")]
    assert table.loc[(OBJECT, "free_float"), (GRIPPER, PRESHAPE, "success %")] == "66.7 % / 60.0 %"


def test_object_names_are_escaped_and_unloadable_meshes_noted(tmp_path: Path) -> None:
    out = make_database(tmp_path / "evil", obj=EVIL, spec="no-such-object.obj")
    text = write_simulation_report(out, tmp_path / "r.html").read_text(encoding="utf-8")
    assert EVIL not in text
    assert "&lt;script&gt;alert(1)&lt;/script&gt;" in text
    assert "no-such-object.obj" in text and "not drawn" in text
    assert "object mesh unavailable" in text


def test_several_databases_go_into_one_report(tmp_path: Path) -> None:
    a = make_database(tmp_path / "a")
    b = make_database(tmp_path / "b", obj="cylinder", spec="cylinder")
    text = write_simulation_report([a, b], tmp_path / "r.html").read_text(encoding="utf-8")
    assert "box · parallel jaw, default" in text
    assert "cylinder · parallel jaw, default" in text
    assert "run a" in text and "run b" in text
    assert len(re.findall(r'src="data:image/png;base64,', text)) == 4  # + MCC heat-map


def test_same_object_in_two_databases_is_told_apart(tmp_path: Path) -> None:
    a, b = make_database(tmp_path / "a"), make_database(tmp_path / "b")
    table = success_table(
        pd.concat([summary(a).assign(database="a"), summary(b).assign(database="b")])
    )
    assert table.index.names == ["database", "object", "context"]
    sections = simulation_sections([a, b], load_object_meshes=False)
    assert "box · parallel jaw, default (b)" in sections[1].html


def test_empty_database_still_renders(tmp_path: Path) -> None:
    out = tmp_path / "empty"
    open_run(out, {"objects": ["box"], "contexts": ["free_float"], "seed": 0})
    text = write_simulation_report(out, tmp_path / "r.html").read_text(encoding="utf-8")
    assert "holds no trials" in text


def test_a_folder_that_is_not_a_database_is_refused(tmp_path: Path) -> None:
    with pytest.raises(DatabaseError, match="not a grasplens database"):
        write_simulation_report(tmp_path, tmp_path / "r.html")

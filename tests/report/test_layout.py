"""What a person sees in the report: wide tables scroll, bars fill their axis, markers and
ticks are readable, and papers are named by title, never as "seed 001"."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from grasplens.cli.common import cli
from grasplens.database import read
from grasplens.report import grasp_positions_figure, success_rate_figure, table_html
from grasplens.report.html import CSS
from grasplens.report.papers import PAPERS
from grasplens.report.simulation import simulation_sections
from grasplens.report.transfer import transfer_sections

from .conftest import CONTEXTS, GRIPPER, OBJECT

#: "seed 001", "Seed 000", "(seed 003)": the project's file names, which read as a random seed.
SEED_FILE_NAME = re.compile(r"\bseed\s+00\d\b", re.IGNORECASE)


def _flat(text: str) -> str:
    return " ".join(text.split())


def test_a_table_wider_than_the_page_scrolls_inside_its_own_box() -> None:
    wide = pd.DataFrame([range(16)], columns=[f"column_{i}" for i in range(16)])
    html = table_html(wide, caption="Outcome counts")
    assert html.startswith('<div class="table-scroll"><table>') and html.endswith("</table></div>")
    rule = re.search(r"div\.table-scroll\s*\{([^}]*)\}", CSS)
    assert rule is not None and "overflow-x: auto" in rule.group(1)


def _summary(rate: float, rate_all: float) -> pd.DataFrame:
    return pd.DataFrame(
        {
            "object": "mug",
            "gripper": GRIPPER,
            "preshape": "c0",
            "context": list(CONTEXTS),
            "success_rate": [rate, rate / 2, rate],
            "success_rate_all": [rate_all, rate_all / 2, rate_all],
        }
    )


def test_each_rate_panel_ends_just_above_its_highest_bar() -> None:
    # The demo's mug: 13 % without collisions, 1.5 % with; on a 0-100 % axis the right
    # panel's bars were 1.5 % of its height.
    fig = success_rate_figure(_summary(0.13, 0.015))
    left, right = fig.axes[:2]
    assert left.get_ylim()[1] == pytest.approx(20.0)
    assert right.get_ylim()[1] == pytest.approx(2.0)
    tallest = max(bar.get_height() for bar in right.patches)
    assert tallest / right.get_ylim()[1] > 0.5


def test_a_rate_of_100_percent_keeps_room_for_its_label() -> None:
    fig = success_rate_figure(_summary(1.0, 0.9))
    assert all(ax.get_ylim()[1] > 100.0 for ax in fig.axes[:2])


@pytest.fixture(scope="module")
def positions_figure(database: Path):
    return grasp_positions_figure(
        read(database), object_name=OBJECT, gripper=GRIPPER, contexts=CONTEXTS
    )


def test_successful_grasps_are_drawn_large_enough_to_see(positions_figure) -> None:
    for ax in positions_figure.axes:
        (points,) = [c for c in ax.collections if c.get_gid() == "successes"]
        # Marker area in points^2: 16 is about 5 px across at the report's 100 dpi.
        assert np.all(points.get_sizes() >= 16.0)


def test_3d_panels_have_few_enough_ticks_that_labels_do_not_overlap(positions_figure) -> None:
    for ax in positions_figure.axes:
        for axis, limits in ((ax.xaxis, ax.get_xlim()), (ax.yaxis, ax.get_ylim())):
            ticks = [t for t in axis.get_majorticklocs() if limits[0] <= t <= limits[1]]
            assert 2 <= len(ticks) <= 5, ticks


def test_report_sections_name_papers_by_title_not_by_seed_file(database: Path) -> None:
    sections = simulation_sections(database, load_object_meshes=False)
    sections += transfer_sections(database)
    text = " ".join(f"{s.title} {s.html}" for s in sections)
    assert not SEED_FILE_NAME.search(text), SEED_FILE_NAME.search(text)
    assert f"[{PAPERS['seed001'].short}, Table 2]" in text


def _help(name: str) -> str:
    return (
        _flat(cli.commands[name].help or "")
        + " "
        + " ".join(
            _flat(p.help or "") for p in cli.commands[name].params if getattr(p, "help", None)
        )
    )


@pytest.mark.parametrize(
    ("command", "papers"),
    [
        ("demo", ["seed000", "seed001", "seed002", "seed003"]),
        ("report", ["seed001"]),
        ("reproduce", ["seed001"]),
    ],
)
def test_cli_help_names_the_papers_as_the_report_does(command: str, papers: list[str]) -> None:
    text = _help(command)
    assert not SEED_FILE_NAME.search(text), SEED_FILE_NAME.search(text)
    for key in papers:
        assert PAPERS[key].short in text, (command, PAPERS[key].short)


@pytest.mark.parametrize("command", ["demo", "reproduce"])
def test_the_random_seed_is_called_a_random_seed(command: str) -> None:
    (seed,) = [p for p in cli.commands[command].params if p.name == "seed"]
    assert seed.help.startswith("Random seed")

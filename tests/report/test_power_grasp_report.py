"""The power-grasp report section: the rates beside the paper's, the v(p) picture, the grasp
picture, and sentences that follow the numbers (a peak session that does not win says so)."""

from __future__ import annotations

import dataclasses
import os

os.environ.setdefault("MUJOCO_GL", "egl")

import pytest  # noqa: E402

from grasplens.planning.session import SessionConfig, run_session  # noqa: E402
from grasplens.report.html import Section  # noqa: E402
from grasplens.report.plots import PNG_SIGNATURE  # noqa: E402
from grasplens.report.power_grasp import (  # noqa: E402
    grasp_picture,
    power_grasp_sections,
    rates_table,
)


@pytest.fixture(scope="module")
def session():
    config = SessionConfig.scaled(1, objects=("cylinder:0.045x0.15",), views=2, seed=1)
    return run_session(config)


def _with_sessions(session, low: bool, peak: bool):
    """The session with every low-session grasp lifted = low and every peak one = peak."""
    grasps = tuple(
        dataclasses.replace(g, lifted={"low": low, "peak": peak}.get(g.phase, g.lifted))
        for g in session.grasps
    )
    return dataclasses.replace(session, grasps=grasps)


def test_the_section_shows_rates_the_curve_and_a_grasp(session):
    (section,) = power_grasp_sections(session)
    assert isinstance(section, Section)
    assert section.title == "Learning session: Power grasp on incomplete point clouds"
    assert section.html.count("data:image/png;base64") == 2
    for text in ("0.0028", "60 %", "85 %", "84 %"):
        assert text in section.html


def test_rates_table_puts_the_simulation_beside_the_paper(session):
    table = rates_table(session)
    assert list(table.columns) == ["measure", "simulation", "paper"]
    row = table.set_index("measure").loc["success, peak-v session"]
    assert row["paper"] == 0.85 and row["simulation"] == session.success("peak")


def test_a_peak_session_that_wins_is_reported_as_winning(session):
    (section,) = power_grasp_sections(_with_sessions(session, low=False, peak=True), picture=False)
    assert "held more often than grasps at its lows (100 % vs 0 %" in section.html


def test_a_peak_session_that_does_not_win_says_so(session):
    (section,) = power_grasp_sections(_with_sessions(session, low=True, peak=False), picture=False)
    assert "did not hold more often" in section.html
    assert "data:image/png;base64" in section.html  # the curve is still there


def test_the_grasp_picture_is_a_small_png(session):
    png = grasp_picture(session)
    assert png is not None and png[:8] == PNG_SIGNATURE
    assert len(png) < 200_000


def test_no_executed_grasp_gives_no_picture(session):
    empty = dataclasses.replace(session, grasps=())
    assert grasp_picture(empty) is None

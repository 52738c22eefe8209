"""The power-grasp report section: the rates beside the paper's, the v(p) picture, the grasp
picture, and sentences that follow the numbers (a peak session that does not win says so)."""

from __future__ import annotations

import dataclasses
import os

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np  # noqa: E402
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


def test_the_grasp_picture_is_a_lit_picture_of_the_hand_on_the_object(session):
    """Seen in the report: a 240 x 180 thumbnail, mostly dark grey. Now large enough to read,
    lit (not dark), and aimed at the hand and the object: the object's colour and the hand's
    grey both fill a real part of the middle of the picture, not a corner of it."""
    import io

    from PIL import Image

    png = grasp_picture(session)
    if png is None:
        pytest.skip("no OpenGL context (set MUJOCO_GL=egl)")
    assert png[:8] == PNG_SIGNATURE and len(png) < 600_000
    image = np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), dtype=float)
    height, width, _ = image.shape
    assert (width, height) == (640, 480)
    assert image.mean() > 100  # lit: the old 240 x 180 thumbnail was mostly dark grey
    middle = image[height // 4 : 3 * height // 4, width // 4 : 3 * width // 4]
    r, g, b = middle[..., 0], middle[..., 1], middle[..., 2]
    orange = (r > g + 40) & (g > b + 20)  # the object (rgba 0.8, 0.55, 0.3)
    assert orange.mean() > 0.05, orange.mean()
    # The hand: its links' blue-grey (the table behind is a neutral grey).
    hand = (b > r + 8) & (abs(r - g) < 6)
    assert hand.mean() > 0.1, hand.mean()


def test_no_executed_grasp_gives_no_picture(session):
    empty = dataclasses.replace(session, grasps=())
    assert grasp_picture(empty) is None

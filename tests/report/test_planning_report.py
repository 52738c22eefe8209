"""The plan's pictures and report section: the PNG, the tables, the too-big note."""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")  # effective only if mujoco is not imported yet

import pytest  # noqa: E402

from grasplens.figures import PNG_SIGNATURE  # noqa: E402
from grasplens.planning import build_arm, plan_grasp, simulated_cloud  # noqa: E402
from grasplens.report import render_report  # noqa: E402
from grasplens.report.planning import (  # noqa: E402
    PLAN_FIGURE,
    plan_figure,
    plan_summary,
    planning_sections,
)

pytestmark = pytest.mark.needs_gl


@pytest.fixture(scope="module")
def cloud():
    return simulated_cloud("box:0.06x0.08x0.1", seed=3)


@pytest.fixture(scope="module")
def arm():
    return build_arm()


def test_section_has_the_figure_the_regions_and_the_ranked_candidates(cloud, arm, tmp_path):
    plan = plan_grasp(cloud.points, "explore", viewpoint=cloud.viewpoint, arm=arm, n=4, m=4)
    sections = planning_sections(plan, tmp_path / "figures")
    assert (tmp_path / "figures" / PLAN_FIGURE).read_bytes()[:8] == PNG_SIGNATURE
    html = sections[0].html
    assert "Power grasp plan (explore)" == sections[0].title
    assert "data:image/png;base64," in html
    assert "Candidates, best score first" in html and "Regions" in html
    # the paper by its short title, not the project's file name "seed 002"
    assert "[Power grasp on incomplete point clouds]" in html and "eed 002" not in html
    assert html.count("<tr>") >= 1 + len(plan.regions) + 1 + 4  # headers + rows
    assert render_report("t", sections, meta={}).startswith("<!DOCTYPE html>")
    lines = plan_summary(plan)
    assert lines[0].startswith("object: 0.10") and any(x.startswith("chosen:") for x in lines)
    fig = plan_figure(plan)
    assert len(fig.axes) == 3
    # every view holds the cloud, the candidates and the chosen star
    assert all(len(ax.collections) >= 3 for ax in fig.axes)


def test_a_too_big_object_gets_a_note_and_no_candidate_table(cloud, arm):
    plan = plan_grasp(cloud.points, viewpoint=cloud.viewpoint, arm=arm, max_span=0.05)
    html = planning_sections(plan)[0].html
    assert 'class="note"' in html and "too big for the hand" in html
    assert "Candidates, best score first" not in html
    assert plan_summary(plan)[-1].startswith("not planned: too big for the hand")

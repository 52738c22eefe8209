"""The soft-gripper section of the report: metric AUCs beside the paper, classifiers, why."""

from __future__ import annotations

import re

import pytest

from grasplens.report import visual_sections
from grasplens.report.visual import PAPER_FINDING
from grasplens.runner import RunConfig, simulate


@pytest.fixture(scope="module")
def soft(tmp_path_factory):
    out = tmp_path_factory.mktemp("soft") / "db"
    config = RunConfig(
        objects=("triangle", "star", "blob", "zigzag"), contexts=("table:0",), hypotheses=30,
        gripper="soft_hand", sampler="top_down",
    )  # fmt: skip
    simulate(config, out, workers=1)
    return out


def test_section_has_aucs_roc_confusion_and_two_explanations(soft):
    (section,) = visual_sections(soft, explanations=2)
    html = section.html
    for metric, finding in PAPER_FINDING.items():
        assert re.search(f"<td[^>]*>{metric.upper()}: ", html) and finding in html
    assert "ROC curves" in html and "Confusion matrix" in html
    assert html.count("this implies the query grasp") == 2
    assert html.count("data:image/png;base64,") == 2 + 2
    # Headers and names a person reads: no stored column names or model keys.
    for raw in ("<th>n_success</th>", "<td>svc</td>", "<td>threshold</td>"):
        assert raw not in html, raw
    assert "<th>successes</th>" in html and "<td>Linear SVC</td>" in html
    # The explanations are named by what a person reads, not by grasp keys (obj/gripper/...).
    alts = re.findall(r'alt="explanation of ([^"]*)"', html)
    assert len(alts) == 2
    for alt in alts:
        assert "/" not in alt and re.fullmatch(r"grasp \d+ of \w+, soft hand \(open\), on a "
                                               r"table, stable pose 0", alt), alt  # fmt: skip


def test_too_few_grasps_of_a_class_is_a_note_not_a_crash(tmp_path):
    out = tmp_path / "db"
    config = RunConfig(
        objects=("star",), contexts=("table:0",), hypotheses=6, gripper="soft_hand",
        sampler="top_down",
    )  # fmt: skip
    simulate(config, out, workers=1)
    (section,) = visual_sections(out)
    assert "No classifiers" in section.html

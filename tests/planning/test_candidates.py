"""Candidate scoring: the task terms, the edge term, the learned term and the best-n choice."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose

from grasplens.errors import PlanningError
from grasplens.learn.lssvm import LSSVMRegressor
from grasplens.perception import ObjectBox
from grasplens.planning.candidates import (
    NEUTRAL_PRIOR,
    ScoreWeights,
    edge_distance,
    edge_term,
    learned_term,
    score_candidates,
    task_term,
)

# A 12 x 6 x 5 cm box along x, centred over (0.1, 0): its top face z = 0.05 and its -y side.
BOX = ObjectBox(
    center=np.array([0.1, 0.0, 0.025]),
    size=(0.12, 0.06, 0.05),
    yaw=0.0,
    axes=np.eye(3),
    too_big=False,
)


def _top_and_side(spacing: float = 0.002) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Points (n, 3), normals (n, 3) and labels (n,): top face 0, -y side 1, a 4 mm strip of
    unlabelled points (-1) along their shared edge, as region growing leaves it."""
    x = np.arange(0.04 + spacing / 2, 0.16, spacing)
    y = np.arange(-0.03 + spacing / 2, 0.03, spacing)
    z = np.arange(spacing / 2, 0.05, spacing)
    gx, gy = np.meshgrid(x, y)
    top = np.column_stack([gx.ravel(), gy.ravel(), np.full(gx.size, 0.05)])
    sx, sz = np.meshgrid(x, z)
    side = np.column_stack([sx.ravel(), np.full(sx.size, -0.03), sz.ravel()])
    pts = np.vstack([top, side])
    normals = np.vstack(
        [np.tile([0, 0, 1.0], (len(top), 1)), np.tile([0, -1.0, 0], (len(side), 1))]
    )
    labels = np.concatenate([np.zeros(len(top), int), np.ones(len(side), int)])
    strip = ((labels == 0) & (pts[:, 1] < -0.026)) | ((labels == 1) & (pts[:, 2] > 0.046))
    labels[strip] = -1
    return pts, normals, labels


def test_handover_prefers_the_end_nearer_toward_and_leaves_the_other_free() -> None:
    pts = np.array([[0.04, 0, 0.05], [0.1, 0, 0.05], [0.16, 0, 0.05]])
    t, end = task_term(pts, BOX, "handover", toward=np.array([-0.5, 0.0, 0.0]))
    assert_allclose(t, [1.0, 0.5, 0.0], atol=1e-12)
    assert_allclose(end, [0.04, 0.0, 0.025], atol=1e-12)
    t, end = task_term(pts, BOX, "handover", toward=np.array([0.9, 0.2, 0.0]))
    assert_allclose(t, [0.0, 0.5, 1.0], atol=1e-12)
    t, _ = task_term(pts, BOX, "handover")  # no reference: the +axes[0] end
    assert_allclose(t, [0.0, 0.5, 1.0], atol=1e-12)


def test_explore_prefers_the_top() -> None:
    pts = np.array([[0.1, 0, 0.05], [0.1, -0.03, 0.025], [0.1, -0.03, 0.0], [0.1, 0, 0.09]])
    t, end = task_term(pts, BOX, "explore")
    assert_allclose(t, [1.0, 0.5, 0.0, 1.0], atol=1e-12)  # clipped above the box
    assert end is None


def test_edge_distance_is_the_distance_to_the_hull_border_or_another_label() -> None:
    pts, _, labels = _top_and_side()
    d = edge_distance(pts, labels)
    assert np.isinf(d[labels < 0]).all()
    top = labels == 0
    centre = np.argmin(np.linalg.norm(pts[top] - [0.1, 0.0, 0.05], axis=1))
    # The top's region spans y in (-0.026, 0.03): the centre is ~2.6 cm from the unlabelled
    # strip and 3 cm from the hull's +y border, 6 cm from the ends.
    assert d[top][centre] == pytest.approx(0.026, abs=0.002)
    corner = np.argmin(np.linalg.norm(pts[top] - [0.04, 0.03, 0.05], axis=1))
    assert d[top][corner] < 0.002
    assert_allclose(edge_term(np.array([0.0, 0.01, 0.02, 0.5])), [0.0, 0.5, 1.0, 1.0])


def test_learned_term_is_the_neutral_prior_without_a_model_and_the_clipped_prediction() -> None:
    curv = np.array([0.0, 0.01, 0.05])
    assert_allclose(learned_term(curv, None), NEUTRAL_PRIOR)
    x = np.linspace(0, 0.1, 30)[:, None]
    model = LSSVMRegressor(gamma=100.0, sigma=0.02).fit(
        x, 1.4 * np.exp(-(((x[:, 0] - 0.05) / 0.02) ** 2)) - 0.2
    )
    v = learned_term(curv, model)
    assert (v >= 0).all() and (v <= 1).all()
    assert v[2] == 1.0 and v[0] == 0.0  # the peak and the low end, clipped
    assert_allclose(v[1], np.clip(model.predict(curv[1:2, None]), 0, 1), atol=1e-12)


@pytest.mark.parametrize("task", ["handover", "explore"])
def test_candidates_follow_the_task_stay_off_edges_and_are_spread(task: str) -> None:
    pts, normals, labels = _top_and_side()
    curvature = np.zeros(len(pts))
    c = score_candidates(
        pts, normals, curvature, labels, BOX, task, n=8, toward=np.array([-0.5, 0, 0])
    )
    assert len(c) == 8
    assert (np.diff(c.score) <= 1e-12).all()  # best first
    gaps = np.linalg.norm(c.points[:, None] - c.points[None], axis=2) + np.eye(8)
    assert gaps.min() >= 0.01
    assert (c.edge > 0.5).all()  # at least 1 cm from every edge
    if task == "handover":
        assert (c.points[:, 0] < 0.09).all()  # the half of the end at x = 0.04, near the arm
    else:
        assert (c.region == 0).all()  # the top
        assert_allclose(c.normals, np.tile([0.0, 0.0, 1.0], (8, 1)))
    assert_allclose(c.score, 0.7 * c.task * c.edge + 0.3 * NEUTRAL_PRIOR, atol=1e-12)
    item = c.to_dicts()[0]
    assert set(item) >= {"point", "normal", "curvature", "score", "region"}


def test_the_learned_term_reorders_candidates_by_curvature() -> None:
    pts, normals, labels = _top_and_side()
    curvature = np.where(pts[:, 1] > 0, 0.05, 0.0)  # the +y half of the top is "curved"
    x = np.linspace(0, 0.06, 20)[:, None]
    model = LSSVMRegressor(gamma=100.0, sigma=0.01).fit(x, (x[:, 0] > 0.03).astype(float))
    c = score_candidates(
        pts, normals, curvature, labels, BOX, "explore", lssvm=model,
        weights=ScoreWeights(task=0.2, learned=0.8), n=3,
    )  # fmt: skip
    assert (c.points[:, 1] > 0).all() and (c.learned > 0.9).all()


def test_no_kept_region_gives_no_candidates() -> None:
    pts, normals, labels = _top_and_side()
    c = score_candidates(
        pts, normals, np.zeros(len(pts)), labels, BOX, "explore", kept=np.full(len(pts), -1)
    )
    assert len(c) == 0 and c.to_dicts() == []


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"task": "throw"}, "task 'throw' is unknown; expected one of handover, explore"),
        ({"n": 0}, "n is 0; expected an integer >= 1"),
        ({"min_separation": -1.0}, "min_separation is -1.0"),
        ({"edge_scale": 0.0}, "edge_scale is 0.0; expected a positive distance"),
        ({"toward": np.array([1.0, np.nan, 0])}, "toward is .*expected a finite \\(3,\\) point"),
        ({"kept": np.zeros(3, int)}, "labels have shape .*expected \\(\\d+,\\), one per point"),
    ],
)
def test_bad_inputs_are_refused_with_the_value_and_the_fix(kwargs: dict, match: str) -> None:
    pts, normals, labels = _top_and_side()
    args = {"task": "handover", **kwargs}
    task = args.pop("task")
    with pytest.raises(PlanningError, match=match):
        score_candidates(pts, normals, np.zeros(len(pts)), labels, BOX, task, **args)


def test_bad_weights_are_refused() -> None:
    with pytest.raises(PlanningError, match="score weights task=-1.*expected two finite numbers"):
        ScoreWeights(task=-1.0)
    with pytest.raises(PlanningError, match="not both 0"):
        ScoreWeights(task=0.0, learned=0.0)

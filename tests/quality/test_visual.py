"""Visual metrics Q1-Q3: hand-computed polygons, degenerate grasps, order invariance, batch."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest
from hypothesis import assume, example, given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose

from grasplens.errors import QualityError
from grasplens.quality.polygon import interior_angles_deg
from grasplens.quality.visual import (
    VISUAL_COLUMNS,
    finger_centroids,
    grasp_polygon,
    q1_regularity,
    q2_centroid_distance,
    q3_area,
    visual_metrics,
    visual_quality,
)

EQUILATERAL = np.array([[0.0, 0.0], [1.0, 0.0], [0.5, math.sqrt(3) / 2]])
RIGHT_ISOSCELES = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]])
# Kite: angles 90 (top), 90 + atan(1/3) twice (sides), 90 - 2 atan(1/3) (bottom); area 2·3/2.
KITE = np.array([[0.0, 1.0], [1.0, 0.0], [0.0, -2.0], [-1.0, 0.0]])
# Arrowhead: ordered about its vertex mean it is non-convex, reflex angle 180 + a at (2, 1).
ARROW = np.array([[0.0, 0.0], [4.0, 0.0], [2.0, 1.0], [2.0, 4.0]])
SQUARE4 = np.array([[-2.0, -2.0], [2.0, -2.0], [2.0, 2.0], [-2.0, 2.0]])


def test_grasp_polygon_orders_ccw_and_drops_duplicates():
    # Finger order is not polygon order: 0, 2, 1, 3 around the square, plus a repeat.
    fingers = [[0, 0], [1, 1], [1, 0], [0, 1], [1 + 1e-12, 1]]
    poly = grasp_polygon(fingers)
    assert poly.shape == (4, 2)
    x, y = poly[:, 0], poly[:, 1]
    signed = 0.5 * (np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))
    assert signed == pytest.approx(1.0)  # positive: counter-clockwise, and a simple square


def test_grasp_polygon_rejects_bad_input():
    with pytest.raises(QualityError, match=r"shape \(n, 2\)"):
        grasp_polygon(np.zeros((3, 3)))
    with pytest.raises(QualityError, match="finite"):
        grasp_polygon([[0, 0], [math.nan, 1]])


def test_q1_equilateral_is_one():
    assert q1_regularity(EQUILATERAL) == pytest.approx(1.0, abs=1e-12)


def test_q1_right_isosceles_by_hand():
    # Angles 90, 45, 45; θref = 60; θmax = 1·120 + 120 = 240; Σ|θ - θref| = 60.
    assert q1_regularity(RIGHT_ISOSCELES) == pytest.approx(0.75, abs=1e-12)


def test_q1_rectangle_is_one_and_kite_by_hand():
    assert q1_regularity([[0, 0], [2, 0], [2, 1], [0, 1]]) == pytest.approx(1.0, abs=1e-12)
    # θref = 90, θmax = 2·90 + 2·90 = 360, Σ|θ - θref| = 4 atan(1/3).
    expected = 1 - 4 * math.degrees(math.atan(1 / 3)) / 360
    assert q1_regularity(KITE) == pytest.approx(expected, abs=1e-12)
    assert expected == pytest.approx(0.795167, abs=1e-6)


def test_q1_non_convex_order_uses_true_interior_angles():
    poly = grasp_polygon(ARROW)
    angles = interior_angles_deg(poly)
    a = math.degrees(math.acos(0.6))
    assert_allclose(np.sort(angles), np.sort([180 + a, 90 - a, 90 - a, a]), atol=1e-9)
    assert q1_regularity(ARROW) == pytest.approx(0.5 - a / 180, abs=1e-12)
    assert q3_area(ARROW) == pytest.approx(6.0, abs=1e-12)  # triangle 8 minus the notch 2


def test_q1_of_a_thin_non_convex_polygon_is_clipped_to_zero():
    # Its reflex angle makes the raw formula negative (about -0.9); Q1 stays in [0, 1].
    pts = [[-0.87, -0.033], [1.27, -0.034], [0.94, 0.005], [1.47, 0.05], [-1.0, -0.12]]
    assert q1_regularity(pts) == 0.0


def test_degenerate_polygons():
    assert q1_regularity([[0, 0], [1, 1]]) == 0.0
    assert q1_regularity([[0, 0], [1, 1], [2, 2], [3, 3]]) == 0.0  # collinear
    assert q3_area([[0, 0], [1, 1], [2, 2]]) == 0.0
    assert q1_regularity([[0, 0], [1, 0], [1, 0], [0, 0]]) == 0.0  # 2 distinct of 4
    assert math.isnan(q1_regularity([[1, 2]]))
    assert math.isnan(q1_regularity([[1, 2], [1, 2]]))  # 1 distinct: no line either
    assert math.isnan(q1_regularity(np.zeros((0, 2))))
    assert math.isnan(q1_regularity([[0, 0], [1, 0], [math.nan, 1]]))
    assert math.isnan(q3_area([[0, 0], [1, 0], [math.nan, 1]]))
    assert q3_area([[1, 2]]) == 0.0
    # A duplicate vertex does not change a triangle.
    assert q1_regularity([*RIGHT_ISOSCELES, RIGHT_ISOSCELES[0]]) == pytest.approx(0.75)


def test_q3_area_by_hand():
    assert q3_area(RIGHT_ISOSCELES) == pytest.approx(0.5)
    assert q3_area(KITE[[2, 0, 3, 1]]) == pytest.approx(3.0)


def test_q2_is_one_when_contact_centroid_is_com():
    com = np.array([3.0, -1.0])
    contacts = EQUILATERAL - EQUILATERAL.mean(axis=0) + com
    assert q2_centroid_distance(contacts, com, SQUARE4 + com) == pytest.approx(1.0, abs=1e-12)


def test_q2_by_hand():
    # d_max = 2√2 (square corners from the origin); contact mean (1, 0).
    q2 = q2_centroid_distance([[1, 0], [1, 1], [1, -1]], [0, 0], SQUARE4)
    assert q2 == pytest.approx(1 - 1 / (2 * math.sqrt(2)), abs=1e-12)
    # Duplicates count once: distinct mean (1, 1.5), at distance √3.25 from the com.
    q2 = q2_centroid_distance([[1, 0], [1, 0], [1, 3]], [0, 0], SQUARE4)
    assert q2 == pytest.approx(1 - math.sqrt(1 + 1.5**2) / (2 * math.sqrt(2)), abs=1e-12)
    # One contact is enough for Q2.
    assert q2_centroid_distance([[2, 2]], [0, 0], SQUARE4) == pytest.approx(0.0, abs=1e-12)


def test_q2_undefined_cases():
    assert math.isnan(q2_centroid_distance(np.zeros((0, 2)), [0, 0], SQUARE4))
    assert math.isnan(q2_centroid_distance([[1, 0]], [0, 0], np.zeros((0, 2))))
    assert math.isnan(q2_centroid_distance([[1, 0]], [math.nan, 0], SQUARE4))
    assert math.isnan(q2_centroid_distance([[1, 0]], [0, 0], [[0, 0]]))  # d_max = 0
    with pytest.raises(QualityError, match=r"com must have shape \(2,\)"):
        q2_centroid_distance([[1, 0]], [0, 0, 0], SQUARE4)


@st.composite
def point_sets(draw):
    n = draw(st.integers(3, 7))
    coord = st.floats(-100, 100, allow_nan=False, allow_infinity=False)
    pts = np.array(draw(st.lists(st.tuples(coord, coord), min_size=n, max_size=n)))
    perm = draw(st.permutations(range(n)))
    return pts, np.array(perm)


@settings(max_examples=200, deadline=None)
@given(point_sets())
def test_q1_q3_do_not_depend_on_finger_order(data):
    pts, perm = data
    q1, q1p = q1_regularity(pts), q1_regularity(pts[perm])
    assert math.isnan(q1) or q1 <= 1 + 1e-12
    assert_allclose(q1p, q1, atol=1e-9)  # NaN matches NaN
    assert_allclose(q3_area(pts[perm]), q3_area(pts), rtol=1e-9, atol=1e-9)


@settings(max_examples=200, deadline=None)
@given(st.lists(st.floats(0, 2 * math.pi, exclude_max=True), min_size=3, max_size=8, unique=True))
@example(angles=[0.0, 7.253394336670249e-151, 3.452891883844198e-247])  # found by CI
def test_convex_polygon_q1_in_unit_interval_and_angles_sum(angles):
    pts = np.stack([np.cos(angles), np.sin(angles)], axis=1)
    poly = grasp_polygon(pts)
    # Angles a hair apart give one point: Q1 is then undefined (NaN), not a polygon's value.
    assume(len(poly) >= 2)
    q1 = q1_regularity(pts)
    assert -1e-9 <= q1 <= 1 + 1e-9
    if len(poly) >= 3 and q3_area(pts) > 1e-6:
        total = interior_angles_deg(poly).sum()
        assert total == pytest.approx(180 * (len(poly) - 2), abs=1e-6)


def test_visual_quality_reasons():
    assert visual_quality(EQUILATERAL, [0.5, 0.3], SQUARE4).reason is None
    assert "collinear" in visual_quality([[0, 0], [1, 1]], [0, 0], SQUARE4).reason
    assert visual_quality(EQUILATERAL).reason == "no centre of mass"
    bad = visual_quality([[1, 2, 3]], [0, 0], SQUARE4)
    assert math.isnan(bad.q1) and "invalid contacts" in bad.reason


def test_visual_metrics_never_raises_for_one_bad_grasp():
    points = [
        EQUILATERAL,
        [[1, 2, 3]],
        None,
        "abc",
        [[1, 2], [3]],
        [[0, 0], [math.nan, 1], [1, 1]],
        [],
        [[0, 0]],
        RIGHT_ISOSCELES,
    ]
    coms = [[0.5, 0.3], [0, 0], [0, 0], [0, 0], [0, 0], [0, 0], [0, 0], [0, 0], "x"]
    contours = [SQUARE4] * 8 + [[[1, 2, 3]]]
    df = visual_metrics(points, coms, contours)
    assert list(df.columns) == list(VISUAL_COLUMNS)
    assert len(df) == len(points)
    assert df["reason"].iloc[0] is None and df["q1"].iloc[0] == pytest.approx(1.0)
    assert df["q1"].iloc[1:8].isna().all()
    assert df["reason"].iloc[1:].notna().all()
    assert df["q1"].iloc[8] == pytest.approx(0.75) and math.isnan(df["q2"].iloc[8])
    assert df["n_contacts"].dtype == pd.Int64Dtype()


def test_visual_metrics_rejects_mismatched_lists():
    with pytest.raises(QualityError, match="com_list has 1 items; expected 2"):
        visual_metrics([EQUILATERAL, EQUILATERAL], [[0, 0]], None)


def test_finger_centroids_weights_by_force_and_orders_by_finger():
    points = np.array([[0.0, 0.0], [4.0, 0.0], [1.0, 1.0], [2.0, 2.0], [4.0, 4.0]])
    forces = np.array([0.0, 0.0, 2.0, 1.0, 3.0])
    fingers = np.array([2, 2, 0, 1, 1])
    out = finger_centroids(points, forces, fingers)
    # finger 0: one contact; finger 1: (1·(2,2) + 3·(4,4)) / 4; finger 2: zero force, plain mean.
    assert_allclose(out, [[1, 1], [3.5, 3.5], [2, 0]], atol=1e-12)
    vec = np.zeros((5, 3))
    vec[:, 2] = forces
    assert_allclose(finger_centroids(np.c_[points, np.ones(5)], vec, fingers)[:, :2], out)


def test_finger_centroids_rejects_bad_shapes():
    with pytest.raises(QualityError, match="one entry per contact"):
        finger_centroids(np.zeros((3, 2)), [1, 1], [0, 1, 2])
    with pytest.raises(QualityError, match="non-negative"):
        finger_centroids(np.zeros((2, 2)), [1, -1], [0, 1])
    with pytest.raises(QualityError, match=r"\(m, 2\) or \(m, 3\)"):
        finger_centroids(np.zeros((2, 4)), [1, 1], [0, 1])


@pytest.mark.parametrize(
    ("points", "forces", "message"),
    [
        ([[0, 0], [1, "x"]], [1, 1], r"points must be a numeric \(m, 2\) or \(m, 3\) array: .*'x'"),
        ([[0, 0], [1]], [1, 1], r"points must be a numeric \(m, 2\) or \(m, 3\) array: .*sequence"),
        (
            [[0, 0], [1, 1]],
            [1, "heavy"],
            r"forces must be a numeric \(m,\) or \(m, k\) array: .*'heavy'",
        ),
    ],
    ids=["text-point", "ragged-points", "text-force"],
)
def test_finger_centroids_names_the_argument_that_is_not_numeric(points, forces, message):
    with pytest.raises(QualityError, match=message):
        finger_centroids(points, forces, [0, 1])


# --- many contacts -----------------------------------------------------------------------------


def _pairwise_distinct(pts):
    """The definition of the distinct contacts: a point within 1e-9 × the largest |coordinate|
    of a point kept before it is dropped."""
    tol = 1e-9 * max(float(np.abs(pts).max()), np.finfo(float).tiny)
    kept = []
    for p in pts:
        if all(math.sqrt((p - q) @ (p - q)) > tol for q in kept):
            kept.append(p)
    return np.array(kept).reshape(-1, 2)


def _rows(a):
    return a[np.lexsort(a.T[::-1])]


@settings(max_examples=300, deadline=None)
@given(
    base=st.tuples(st.floats(-1e3, 1e3), st.floats(-1e3, 1e3)),
    step=st.sampled_from([0.3, 0.5, 0.7, 0.999, 1.0, 1.001, 1.4, 2.1]),
    cells=st.lists(st.tuples(st.integers(0, 4), st.integers(0, 4)), min_size=17, max_size=80),
)
def test_many_contacts_drop_the_same_duplicates_as_the_pairwise_rule(base, step, cells):
    # Points a fraction of the tolerance apart, in chains: the grid that handles more than a few
    # contacts must keep exactly the points the pairwise comparison keeps.
    scale = max(abs(base[0]), abs(base[1]), 1.0)
    pts = np.asarray(base) + np.asarray(cells, dtype=float) * step * 1e-9 * scale
    assert np.array_equal(_rows(grasp_polygon(pts)), _rows(_pairwise_distinct(pts)))


def test_a_regular_polygon_of_many_contacts_by_hand():
    # 200 fingers on a circle of radius 3, each given twice (1e-12 apart, within the 3e-9
    # tolerance), shuffled: the polygon is the regular 200-gon.
    n, r = 200, 3.0
    turn = 2 * np.pi * np.arange(n) / n
    ring = r * np.c_[np.cos(turn), np.sin(turn)]
    pts = np.random.default_rng(0).permutation(np.r_[ring, ring + 1e-12])
    poly = grasp_polygon(pts)
    assert len(poly) == n
    x, y = poly[:, 0], poly[:, 1]
    assert 0.5 * (np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))) > 0  # CCW
    assert q1_regularity(pts) == pytest.approx(1.0, abs=1e-9)
    assert q3_area(pts) == pytest.approx(n / 2 * r**2 * math.sin(2 * math.pi / n), rel=1e-12)
    # p_c is the circle's centre; d_max from (0.5, 0) is the far corners (-5, ±5).
    q2 = q2_centroid_distance(pts, [0.5, 0.0], SQUARE4 * 2.5)
    assert q2 == pytest.approx(1 - 0.5 / math.hypot(5.5, 5.0), abs=1e-9)


def test_twenty_thousand_contacts_get_their_metrics():
    # Was quadratic (130 s for 20,000 contacts); bench/metrics_scaling.py times it.
    rng = np.random.default_rng(0)
    n = 20_000
    spread = rng.uniform(0, 1000, (n, 2))
    clicks = rng.integers(0, 50, (n, 2)).astype(float)  # pixel clicks: many repeats
    same = np.full((n, 2), 3.0)
    results = [visual_quality(p, [500, 500], SQUARE4 * 250 + 500) for p in (spread, clicks, same)]
    assert [r.n_contacts for r in results] == [n, n, n]
    assert len(grasp_polygon(clicks)) == len(np.unique(clicks, axis=0))
    assert len(grasp_polygon(same)) == 1 and math.isnan(results[2].q1)
    assert results[0].q3 > 0 and results[1].q3 > 0


def test_finger_centroids_of_many_fingers_by_hand():
    # Finger k touches at (k, 0) with force 1 and at (k, 3) with force 2: centroid (k, 2).
    k = np.arange(30_000)
    points = np.r_[np.c_[k, np.zeros_like(k)], np.c_[k, np.full_like(k, 3)]].astype(float)
    forces = np.r_[np.ones(len(k)), np.full(len(k), 2.0)]
    order = np.random.default_rng(0).permutation(len(points))
    fingers = np.r_[k, k][order]
    out = finger_centroids(points[order], forces[order], fingers)
    assert_allclose(out, np.c_[k, np.full(len(k), 2.0)], rtol=0, atol=1e-12)
    as_text = finger_centroids(points[order], forces[order], fingers.astype(str))
    assert_allclose(as_text, out[np.argsort(k.astype(str))], rtol=0, atol=1e-12)

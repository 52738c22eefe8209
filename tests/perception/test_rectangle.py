"""The minimum-area rectangle by rotating calipers, against shapely, and the object's box."""

from __future__ import annotations

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose

from grasplens.perception import PerceptionError, Plane, min_area_rectangle, object_box

from .conftest import box_points, cylinder_points


def rectangle_corners(center: np.ndarray, size: tuple[float, float], angle: float) -> np.ndarray:
    """(4, 2) corners of a rectangle given as min_area_rectangle returns it."""
    along = np.array([np.cos(angle), np.sin(angle)])
    across = np.array([-along[1], along[0]])
    signs = np.array([[1, 1], [-1, 1], [-1, -1], [1, -1]]) / 2
    return center + signs[:, :1] * size[0] * along + signs[:, 1:] * size[1] * across


def random_cloud(seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    n = int(rng.integers(3, 200))
    kind = seed % 3
    if kind == 0:
        pts = rng.uniform(-1, 1, size=(n, 2))
    elif kind == 1:  # an elongated blob at an angle
        pts = rng.normal(size=(n, 2)) * [0.3, 0.02]
        a = rng.uniform(-np.pi, np.pi)
        pts = pts @ np.array([[np.cos(a), np.sin(a)], [-np.sin(a), np.cos(a)]])
    else:  # points on a circle: many hull vertices
        phi = rng.uniform(0, 2 * np.pi, n)
        pts = np.column_stack([np.cos(phi), np.sin(phi)]) * 0.05
    return pts + rng.uniform(-5, 5, size=2)


@pytest.mark.parametrize("seed", range(60))
def test_area_matches_shapely_and_the_rectangle_encloses_the_points(seed: int) -> None:
    pts = random_cloud(seed)
    center, (length, width), angle = min_area_rectangle(pts)
    expected = shapely.minimum_rotated_rectangle(shapely.MultiPoint(pts)).area
    assert_allclose(length * width, expected, rtol=1e-9, atol=1e-12)
    assert length >= width >= 0
    assert -np.pi / 2 < angle <= np.pi / 2
    # every point lies inside the returned rectangle
    along = np.array([np.cos(angle), np.sin(angle)])
    across = np.array([-along[1], along[0]])
    rel = pts - center
    assert (np.abs(rel @ along) <= length / 2 + 1e-9).all()
    assert (np.abs(rel @ across) <= width / 2 + 1e-9).all()
    corners = rectangle_corners(center, (length, width), angle)
    assert shapely.Polygon(corners).buffer(1e-9).covers(shapely.MultiPoint(pts))


@settings(max_examples=60, deadline=None)
@given(
    seed=st.integers(0, 10_000),
    turn=st.floats(-np.pi, np.pi),
    shift=st.tuples(st.floats(-10, 10), st.floats(-10, 10)),
)
def test_rotating_and_shifting_the_points_moves_the_rectangle_with_them(
    seed: int, turn: float, shift: tuple[float, float]
) -> None:
    pts = np.random.default_rng(seed).uniform(-1, 1, size=(40, 2)) * [0.2, 0.05]
    c, s = np.cos(turn), np.sin(turn)
    rot = np.array([[c, -s], [s, c]])
    center, size, angle = min_area_rectangle(pts)
    center2, size2, angle2 = min_area_rectangle(pts @ rot.T + shift)
    assert_allclose(size2, size, rtol=1e-9, atol=1e-12)
    assert_allclose(center2, rot @ center + shift, atol=1e-9)
    # the length axis turns with the points (as an undirected line)
    assert abs(np.sin(angle2 - angle - turn)) < 1e-6


def test_axis_aligned_rectangle() -> None:
    pts = np.array([[0, 0], [4, 0], [4, 1], [0, 1], [2, 0.5], [1, 0.2]], dtype=float)
    center, (length, width), angle = min_area_rectangle(pts)
    assert_allclose(center, [2, 0.5], atol=1e-12)
    assert_allclose([length, width], [4, 1], atol=1e-12)
    assert angle == pytest.approx(0.0, abs=1e-12)
    _, _, upright = min_area_rectangle(pts[:, ::-1])
    assert upright == pytest.approx(np.pi / 2)  # the half-open range includes +pi/2


def test_collinear_and_repeated_points_give_a_segment() -> None:
    line = np.array([[0.0, 0.0], [1.0, 1.0], [3.0, 3.0], [2.0, 2.0]])
    center, (length, width), angle = min_area_rectangle(line)
    assert_allclose(center, [1.5, 1.5], atol=1e-12)
    assert_allclose([length, width], [3 * np.sqrt(2), 0.0], atol=1e-12)
    assert angle == pytest.approx(np.pi / 4)
    center, size, angle = min_area_rectangle(np.array([[0.5, 0.2], [0.5, 0.2], [0.5, 0.2]]))
    assert_allclose(center, [0.5, 0.2])
    assert size == (0.0, 0.0)
    assert angle == 0.0
    _, (length, width), angle = min_area_rectangle(np.array([[0.0, 0.0], [0.0, 2.0]]))
    assert (length, width) == (pytest.approx(2.0), 0.0)
    assert angle == pytest.approx(np.pi / 2)


def test_rectangle_errors() -> None:
    with pytest.raises(PerceptionError, match=r"points_xy has shape \(4, 3\); expected \(n, 2\)"):
        min_area_rectangle(np.zeros((4, 3)))
    with pytest.raises(PerceptionError, match=r"points_xy has 0 points; expected at least one"):
        min_area_rectangle(np.zeros((0, 2)))
    with pytest.raises(PerceptionError, match=r"points_xy cannot be read as numbers"):
        min_area_rectangle([["a", "b"]])
    with pytest.raises(PerceptionError, match=r"points_xy has NaN or inf"):
        min_area_rectangle(np.array([[0.0, 0.0], [1.0, np.inf], [0.0, 1.0]]))


TABLE = Plane(normal=np.array([0.0, 0.0, 1.0]), offset=0.0)


def test_object_box_of_a_partial_box_cloud() -> None:
    rng = np.random.default_rng(3)
    pts, _ = box_points(rng, size=(0.12, 0.07, 0.09), center_xy=(0.02, -0.01), yaw=0.4)
    box = object_box(pts, TABLE, max_span=0.10)
    assert_allclose(box.size, (0.12, 0.07, 0.09), atol=0.002)
    assert_allclose(box.center, (0.02, -0.01, 0.045), atol=0.002)
    assert np.sin(box.yaw - 0.4) == pytest.approx(0.0, abs=0.01)
    assert_allclose(box.axes[2], [0, 0, 1])
    assert not box.too_big
    assert object_box(pts, TABLE, max_span=0.05).too_big  # 7 cm wide, 5 cm hand


def test_object_box_on_a_tilted_table_measures_height_along_its_normal() -> None:
    rng = np.random.default_rng(4)
    pts, _ = cylinder_points(rng, radius=0.03, height=0.1)
    tilt = 0.3  # turn the scene about x; the table turns with it
    rot = np.array([[1, 0, 0], [0, np.cos(tilt), -np.sin(tilt)], [0, np.sin(tilt), np.cos(tilt)]])
    plane = Plane(normal=rot @ [0.0, 0.0, 1.0], offset=-0.2)
    moved = pts @ rot.T + plane.normal * 0.2
    box = object_box(moved, plane)
    # the visible half of the rim spans 6 cm one way; the cap, sampled inside it, 5.6 cm
    assert_allclose(box.size, (0.06, 0.06, 0.1), atol=0.0045)
    assert plane.signed_distance(box.center[None])[0] == pytest.approx(0.05, abs=1e-6)
    assert not box.too_big


def test_object_box_rejects_a_non_positive_span() -> None:
    with pytest.raises(PerceptionError, match=r"max_span is 0.0; expected a positive hand span"):
        object_box(np.ones((5, 3)), TABLE, max_span=0.0)
    with pytest.raises(PerceptionError, match=r"max_span is 8cm; expected a positive hand span"):
        object_box(np.ones((5, 3)), TABLE, max_span="8cm")  # type: ignore[arg-type]

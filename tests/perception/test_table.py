"""The table plane by seeded RANSAC, and the object's cluster above it."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose

from grasplens.perception import PerceptionError, Plane, find_table_plane, object_cluster

from .conftest import VIEWPOINT, box_points, scene, table_points


def tilted_plane_with_outliers(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, float]:
    """60 % of the points on the plane normal . x = 0.3 (with 1 mm noise), 40 % uniform."""
    normal = np.array([0.2, -0.3, 0.93])
    normal /= np.linalg.norm(normal)
    u = np.cross(normal, [1.0, 0, 0])
    u /= np.linalg.norm(u)
    w = np.cross(normal, u)
    st = rng.uniform(-0.4, 0.4, size=(3000, 2))
    on = 0.3 * normal + st[:, :1] * u + st[:, 1:] * w + rng.normal(0, 0.001, (3000, 1)) * normal
    off = rng.uniform(-0.5, 0.8, size=(2000, 3))
    pts = np.vstack([on, off])
    return pts[rng.permutation(len(pts))], normal, -0.3


def test_ransac_finds_a_known_plane_among_outliers() -> None:
    pts, normal, offset = tilted_plane_with_outliers(np.random.default_rng(0))
    fit = find_table_plane(pts, threshold=0.004, rng=1, viewpoint=normal * 2)
    assert_allclose(fit.plane.normal, normal, atol=2e-3)
    assert fit.plane.offset == pytest.approx(offset, abs=1e-3)
    assert np.linalg.norm(fit.plane.normal) == pytest.approx(1.0)
    distance = np.abs(pts @ normal + offset)
    truly_on = distance < 0.003
    assert fit.inliers[truly_on].mean() > 0.95
    assert fit.inliers.sum() < 3300  # few of the 2000 outliers


def test_the_same_seed_gives_the_same_plane_and_a_generator_is_accepted() -> None:
    pts, _, _ = tilted_plane_with_outliers(np.random.default_rng(5))
    a = find_table_plane(pts, rng=7, iterations=20)
    b = find_table_plane(pts, rng=np.random.default_rng(7), iterations=20)
    assert_allclose(a.plane.normal, b.plane.normal, rtol=0, atol=0)
    assert a.plane.offset == b.plane.offset
    np.testing.assert_array_equal(a.inliers, b.inliers)


def test_normal_points_towards_the_camera_or_the_object() -> None:
    rng = np.random.default_rng(2)
    obj, _ = box_points(rng)
    pts = scene(rng, obj, noise=0.0005)
    flipped = pts * [1, 1, -1]  # the same scene upside down: the object below the table
    assert find_table_plane(pts, rng=0).plane.normal[2] > 0.999
    assert find_table_plane(flipped, rng=0).plane.normal[2] < -0.999
    below = find_table_plane(pts, rng=0, viewpoint=[0.0, 0.0, -1.0]).plane
    assert below.normal[2] < -0.999  # a camera under a glass table sees its underside


def test_cluster_keeps_the_object_and_drops_table_and_strays() -> None:
    rng = np.random.default_rng(3)
    obj, _ = box_points(rng, size=(0.1, 0.06, 0.08), center_xy=(0.0, 0.0), spacing=0.004)
    table = table_points(rng, noise=0.0005)
    stray = np.array([[0.2, 0.2, 0.05], [0.21, 0.2, 0.05], [-0.2, 0.15, 0.3]])  # far clutter
    pts = np.vstack([table, obj, stray])
    fit = find_table_plane(pts, rng=0, viewpoint=VIEWPOINT)
    idx = object_cluster(pts, fit.plane, min_height=0.005, radius=0.01)
    n_table = len(table)
    assert (idx >= n_table).all() and (idx < n_table + len(obj)).all()
    high_enough = obj[:, 2] > 0.006
    assert len(idx) >= high_enough.sum() - 5
    assert (np.diff(idx) > 0).all()
    capped = object_cluster(pts, fit.plane, min_height=0.005, max_height=0.04)
    assert pts[capped, 2].max() <= 0.041


def test_table_errors() -> None:
    flat = table_points(np.random.default_rng(0))[:50]
    with pytest.raises(PerceptionError, match=r"cloud has 2 points; expected at least 3"):
        find_table_plane(np.zeros((2, 3)))
    with pytest.raises(PerceptionError, match=r"threshold is 0; expected a positive distance"):
        find_table_plane(flat, threshold=0)
    with pytest.raises(
        PerceptionError, match=r"iterations is 0; expected an integer of at least 1"
    ):
        find_table_plane(flat, iterations=0)
    with pytest.raises(PerceptionError, match=r"iterations is 2.5; expected an integer"):
        find_table_plane(flat, iterations=2.5)  # type: ignore[arg-type]
    # before: 0 scored every hypothesis on no points and kept the first, -1 a raw ValueError
    for bad in (0, -1):
        with pytest.raises(PerceptionError, match=rf"eval_points is {bad}; expected an integer"):
            find_table_plane(flat, eval_points=bad)
    with pytest.raises(PerceptionError, match=r"rng is 'x'; expected a numpy Generator"):
        find_table_plane(flat, rng="x")  # type: ignore[arg-type]
    line = np.outer(np.linspace(0, 1, 20), [1.0, 2.0, 3.0])
    with pytest.raises(PerceptionError, match=r"every sampled triple is collinear"):
        find_table_plane(line)
    with pytest.raises(PerceptionError, match=r"viewpoint is \[1.0, 2.0\]; expected a finite"):
        find_table_plane(flat, viewpoint=[1.0, 2.0])


def test_cluster_errors() -> None:
    plane = Plane(normal=np.array([0.0, 0.0, 1.0]), offset=0.0)
    flat = table_points(np.random.default_rng(0))
    with pytest.raises(PerceptionError, match=r"no point .* is more than 0.008 m above the table"):
        object_cluster(flat, plane)
    with pytest.raises(PerceptionError, match=r"radius is -1; expected a positive distance"):
        object_cluster(flat, plane, radius=-1)
    with pytest.raises(PerceptionError, match=r"min_height is 0; expected a positive"):
        object_cluster(flat, plane, min_height=0)


def test_a_dense_cloud_is_clustered_in_linear_memory_like_the_exact_graph(monkeypatch) -> None:
    """Above EXACT_CLUSTER_POINTS each point links to its nearest few within the radius (a
    million-point object has too many pairs): the object found is the same."""
    import grasplens.perception.table as table_module

    rng = np.random.default_rng(3)
    obj, _ = box_points(rng, size=(0.1, 0.06, 0.08), center_xy=(0.0, 0.0), spacing=0.004)
    second, _ = box_points(rng, size=(0.04, 0.04, 0.04), center_xy=(0.15, 0.1), spacing=0.004)
    pts = np.vstack([table_points(rng, noise=0.0005), obj, second])
    fit = find_table_plane(pts, rng=0, viewpoint=VIEWPOINT)
    exact = object_cluster(pts, fit.plane, min_height=0.005, radius=0.01)
    monkeypatch.setattr(table_module, "EXACT_CLUSTER_POINTS", 10)
    near = object_cluster(pts, fit.plane, min_height=0.005, radius=0.01)
    np.testing.assert_array_equal(near, exact)
    assert len(exact) > 1000

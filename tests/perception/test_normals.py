"""Normals by local PCA, oriented towards the camera, and curvature λ0 / (λ0 + λ1 + λ2)."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose

from grasplens.perception import PerceptionError, estimate_normals, nearest_neighbors

from .conftest import table_points


def sphere_points(rng: np.random.Generator, n: int, radius: float) -> np.ndarray:
    v = rng.normal(size=(n, 3))
    return radius * v / np.linalg.norm(v, axis=1, keepdims=True)


def test_normals_of_a_sphere_point_outwards_when_the_camera_is_outside() -> None:
    rng = np.random.default_rng(0)
    pts = sphere_points(rng, 4000, 0.05)
    camera = np.array([0.0, 0.0, 0.5])
    # the cap the camera sees: outward normal facing it (with a margin for the grazing rim)
    visible = pts[np.einsum("ij,ij->i", pts, camera - pts) > 0.05 * 0.01]
    normals, _ = estimate_normals(visible, k=16, viewpoint=camera)
    outward = visible / 0.05
    assert np.einsum("ij,ij->i", normals, outward).min() > 0.95
    assert_allclose(np.linalg.norm(normals, axis=1), 1.0, atol=1e-12)


def test_normals_turn_to_the_viewpoint_from_inside() -> None:
    pts = sphere_points(np.random.default_rng(1), 3000, 0.05)
    normals, _ = estimate_normals(pts, k=16, viewpoint=(0.0, 0.0, 0.0))
    assert np.einsum("ij,ij->i", normals, pts / 0.05).max() < -0.95


def test_curvature_is_zero_on_a_plane_and_large_on_a_small_sphere() -> None:
    rng = np.random.default_rng(2)
    plane = table_points(rng, half=0.05, spacing=0.003)
    _, flat = estimate_normals(plane, k=16, viewpoint=(0.0, 0.0, 1.0))
    assert flat.max() < 1e-12

    # Spheres sampled about 3 mm apart, as the object clouds are. For a patch of radius rho on a
    # sphere of radius r the surface variation is about rho^2 / (24 r^2) (here rho ~ 7 mm).
    def sphere(radius: float) -> np.ndarray:
        return sphere_points(rng, int(4 * np.pi * radius**2 / 0.003**2), radius)

    _, curved = estimate_normals(sphere(0.015), k=16, viewpoint=(0.0, 0.0, 1.0))
    assert np.median(curved) > 0.006
    assert curved.max() <= 1 / 3 + 1e-12
    _, wide = estimate_normals(sphere(0.1), k=16, viewpoint=(0.0, 0.0, 1.0))
    assert np.median(wide) < np.median(curved) / 20  # 6.7 x the radius: ~45 x flatter


def test_reusing_a_neighbour_query_gives_the_same_result() -> None:
    pts = sphere_points(np.random.default_rng(3), 500, 0.05)
    idx = nearest_neighbors(pts, 12)
    assert idx.shape == (500, 12) and (idx[:, 0] == np.arange(500)).all()
    a = estimate_normals(pts, k=12, viewpoint=(0, 0, 1.0))
    b = estimate_normals(pts, viewpoint=(0, 0, 1.0), neighbors=idx)
    assert_allclose(a[0], b[0], atol=1e-12)
    assert_allclose(a[1], b[1], atol=1e-12)


def test_coincident_points_have_zero_curvature_not_nan() -> None:
    _, curvature = estimate_normals(np.ones((10, 3)), k=5)
    assert_allclose(curvature, 0.0)


def test_normal_errors() -> None:
    pts = sphere_points(np.random.default_rng(4), 20, 0.05)
    with pytest.raises(PerceptionError, match=r"k is 2; expected an integer of at least 3"):
        nearest_neighbors(pts, 2)
    with pytest.raises(PerceptionError, match=r"has 20 points, fewer than k = 30 .*lower k"):
        estimate_normals(pts, k=30)
    with pytest.raises(
        PerceptionError, match=r"viewpoint is \[0.0, np.nan|viewpoint is \[0.0, nan"
    ):
        estimate_normals(pts, viewpoint=(0.0, np.nan, 1.0))
    with pytest.raises(PerceptionError, match=r"neighbors has shape \(19, 5\); expected \(20, k\)"):
        estimate_normals(pts, neighbors=np.zeros((19, 5), dtype=int))


def test_bad_neighbour_indices_and_k_are_refused_not_raw_index_errors():
    pts = sphere_points(np.random.default_rng(5), 20, 0.05)
    with pytest.raises(PerceptionError, match=r"k is 3.5; expected an integer"):
        nearest_neighbors(pts, 3.5)  # type: ignore[arg-type]
    with pytest.raises(PerceptionError, match=r"indices from 0 to 99; expected 0 to 19"):
        estimate_normals(pts, neighbors=np.full((20, 4), 99) * (np.arange(4) > 0))
    with pytest.raises(PerceptionError, match=r"indices from -1 to"):
        estimate_normals(pts, neighbors=np.full((20, 4), -1))
    with pytest.raises(PerceptionError, match=r"dtype float64; expected integer indices"):
        estimate_normals(pts, neighbors=np.zeros((20, 4)))
    # one neighbour (the point itself) gives no plane: a zero covariance, an arbitrary normal
    with pytest.raises(PerceptionError, match=r"shape \(20, 1\); expected \(20, k\) with k >= 3"):
        estimate_normals(pts, neighbors=np.arange(20)[:, None])

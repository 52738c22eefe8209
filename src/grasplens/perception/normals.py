"""Surface normals and curvature of a cloud by local PCA over each point's k nearest neighbours.

For each point the covariance of its k nearest neighbours (scipy's KD-tree, the point itself
included) has eigenvalues λ0 <= λ1 <= λ2; the normal is λ0's eigenvector, turned towards the
camera (a camera sees only surfaces facing it), and the curvature is the surface variation
λ0 / (λ0 + λ1 + λ2): 0 on a plane, at most 1/3 for isotropic scatter. Not for meshes (their
normals come from faces) nor for orienting normals of a complete, closed cloud.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from grasplens.perception.clouds import PerceptionError, as_points

__all__ = ["estimate_normals", "nearest_neighbors"]


def nearest_neighbors(points: np.ndarray, k: int) -> np.ndarray:
    """Indices of each point's k nearest neighbours, itself first.

    points : (n, 3) float, metres. Returns (n, k) int. Raises :class:`PerceptionError` when
    k < 3 or the cloud has fewer than k points.
    """
    pts = as_points(points, "cloud")
    if isinstance(k, bool) or not isinstance(k, int | np.integer) or k < 3:
        raise PerceptionError(f"k is {k!r}; expected an integer of at least 3 neighbours")
    if pts.shape[0] < k:
        raise PerceptionError(
            f"the cloud has {pts.shape[0]} points, fewer than k = {k} neighbours; expected at "
            "least k points (lower k)"
        )
    _, idx = cKDTree(pts).query(pts, k=k)
    return np.asarray(idx, dtype=np.intp).reshape(pts.shape[0], k)


def _as_neighbors(neighbors: object, n: int) -> np.ndarray:
    """A caller's (n, k) neighbour indices, checked: integers in [0, n), k >= 3."""
    idx = np.asarray(neighbors)
    if idx.ndim != 2 or idx.shape[0] != n or idx.shape[1] < 3:
        raise PerceptionError(
            f"neighbors has shape {idx.shape}; expected ({n}, k) with k >= 3 from "
            "nearest_neighbors(points, k)"
        )
    if not np.issubdtype(idx.dtype, np.integer):
        raise PerceptionError(
            f"neighbors has dtype {idx.dtype}; expected integer indices from nearest_neighbors"
        )
    if idx.size and (idx.min() < 0 or idx.max() >= n):
        raise PerceptionError(
            f"neighbors holds indices from {int(idx.min())} to {int(idx.max())}; expected "
            f"0 to {n - 1}, rows of this cloud (from nearest_neighbors on the same points)"
        )
    return idx


def estimate_normals(
    points: np.ndarray,
    *,
    k: int = 16,
    viewpoint: np.ndarray | tuple[float, float, float] = (0.0, 0.0, 0.0),
    neighbors: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Normals oriented towards a viewpoint, and curvature, by PCA of k nearest neighbours.

    points : (n, 3) float, metres, the cloud's frame.
    k : neighbours per point, the point included.
    viewpoint : (3,) float, metres, the camera position in the cloud's frame (the origin for a
        cloud in the camera's own frame); each normal n at p satisfies n · (viewpoint - p) >= 0.
    neighbors : (n, k) int from :func:`nearest_neighbors`, to reuse a query.

    Returns ``(normals, curvature)``: (n, 3) unit vectors and (n,) float in [0, 1/3]
    (λ0 / (λ0 + λ1 + λ2); 0 where all neighbours coincide).
    """
    pts = as_points(points, "cloud")
    vp = np.asarray(viewpoint, dtype=np.float64).reshape(-1)
    if vp.shape != (3,) or not np.isfinite(vp).all():
        raise PerceptionError(
            f"viewpoint is {np.asarray(viewpoint).tolist()}; expected a finite (3,) camera "
            "position in metres"
        )
    idx = nearest_neighbors(pts, k) if neighbors is None else _as_neighbors(neighbors, len(pts))
    local = pts[idx]  # (n, k, 3)
    local = local - local.mean(axis=1, keepdims=True)
    cov = np.matmul(local.transpose(0, 2, 1), local) / idx.shape[1]
    eigval, eigvec = np.linalg.eigh(cov)  # ascending eigenvalues
    normals = eigvec[:, :, 0]
    total = eigval.sum(axis=1)
    curvature = np.divide(
        np.clip(eigval[:, 0], 0.0, None), total, out=np.zeros_like(total), where=total > 0
    )
    flip = np.einsum("ij,ij->i", normals, vp - pts) < 0
    normals[flip] *= -1.0
    return np.ascontiguousarray(normals), curvature

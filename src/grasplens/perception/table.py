"""The table under the object: its plane by RANSAC, then the object's cluster above it.

:func:`find_table_plane` fits the dominant plane of a cloud by RANSAC (every random draw from one
seeded ``numpy.random.Generator``, so a seed gives the same plane) and refines it by least
squares on its inliers; its normal points up, towards the object. :func:`object_cluster` keeps the
points above the plane by more than a tolerance and returns the largest connected component of
their radius graph (scipy's KD-tree), i.e. the object without stray points and clutter. Not for
scenes with several objects to tell apart (the largest cluster wins) nor for non-planar supports.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from grasplens.perception.clouds import PerceptionError, as_points

__all__ = ["Plane", "TableFit", "find_table_plane", "object_cluster"]


@dataclass(frozen=True)
class Plane:
    """A plane ``normal · x + offset = 0`` in the cloud's frame.

    normal : (3,) float, unit, pointing to the side the object stands on.
    offset : float, metres.
    """

    normal: np.ndarray
    offset: float

    def signed_distance(self, points: np.ndarray) -> np.ndarray:
        """Height above the plane: (n,) float, metres, for points (n, 3) in the cloud's frame."""
        return np.asarray(points, dtype=np.float64) @ self.normal + self.offset

    def basis(self) -> tuple[np.ndarray, np.ndarray]:
        """Two unit in-plane axes (u, w) with u x w = normal; u is the cloud's x-axis projected
        on the plane (its y-axis if x is nearly normal to the plane)."""
        ref = np.eye(3)[0] if abs(self.normal[0]) < 0.9 else np.eye(3)[1]
        u = ref - (ref @ self.normal) * self.normal
        u /= np.linalg.norm(u)
        return u, np.cross(self.normal, u)


@dataclass(frozen=True)
class TableFit:
    """The table found in a cloud: its plane and which points lie on it.

    inliers : (n,) bool, the points within the RANSAC threshold of the refined plane.
    """

    plane: Plane
    inliers: np.ndarray


def _plane_through(points: np.ndarray) -> tuple[np.ndarray, float]:
    """Least-squares plane of (m, 3) points: unit normal and offset."""
    centroid = points.mean(axis=0)
    _, _, vt = np.linalg.svd(points - centroid, full_matrices=False)
    normal = vt[2]
    return normal, float(-normal @ centroid)


def find_table_plane(
    points: np.ndarray,
    *,
    threshold: float = 0.004,
    iterations: int = 200,
    rng: np.random.Generator | int | None = 0,
    viewpoint: np.ndarray | None = None,
    eval_points: int = 4000,
) -> TableFit:
    """The dominant plane of a cloud by RANSAC, refined by least squares on its inliers.

    points : (n, 3) float, metres, the cloud's frame; n >= 3.
    threshold : metres, a point within this distance of a plane is its inlier.
    iterations : number of random 3-point hypotheses.
    rng : a Generator, or a seed for one; every random draw (hypotheses, the subset used to
        score them) comes from it, so a seed gives the same plane.
    viewpoint : (3,) float, metres, the camera position; the normal is turned towards it (a
        camera sees the table's top). None: towards the side holding more of the off-plane
        points (the object stands on the table).
    eval_points : hypotheses are scored on a random subset of this many points (all if fewer);
        the winner is refit and its inliers counted on the whole cloud.

    Raises :class:`PerceptionError` for a cloud with fewer than 3 points, bad parameters, or
    when no hypothesis spans a plane (all points collinear).
    """
    pts = as_points(points, "cloud", min_points=3)
    if not threshold > 0:
        raise PerceptionError(f"threshold is {threshold}; expected a positive distance in metres")
    for name, value, least in (("iterations", iterations, 1), ("eval_points", eval_points, 3)):
        if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < least:
            raise PerceptionError(f"{name} is {value!r}; expected an integer of at least {least}")
    try:
        gen = np.random.default_rng(rng)  # a Generator passes through unchanged
    except (TypeError, ValueError) as exc:
        raise PerceptionError(
            f"rng is {rng!r}; expected a numpy Generator, an integer seed or None ({exc})"
        ) from exc
    n = pts.shape[0]
    sample = gen.integers(0, n, size=(iterations, 3))
    a, b, c = pts[sample[:, 0]], pts[sample[:, 1]], pts[sample[:, 2]]
    normals = np.cross(b - a, c - a)
    norms = np.linalg.norm(normals, axis=1)
    valid = norms > 1e-12 * max(float(np.ptp(pts, axis=0).max()), 1e-300) ** 2
    if not valid.any():
        raise PerceptionError(
            f"no plane found in a cloud of {n} points: every sampled triple is collinear; "
            "expected a cloud with a table surface"
        )
    normals = normals[valid] / norms[valid, None]
    offsets = -np.einsum("ij,ij->i", normals, a[valid])
    subset = pts if n <= eval_points else pts[gen.choice(n, size=eval_points, replace=False)]
    counts = (np.abs(subset @ normals.T + offsets) < threshold).sum(axis=0)
    best = int(np.argmax(counts))
    normal, offset = normals[best], float(offsets[best])
    # Refine twice: the least-squares plane of the inliers, then its own inliers.
    for _ in range(2):
        inliers = np.abs(pts @ normal + offset) < threshold
        if inliers.sum() >= 3:
            normal, offset = _plane_through(pts[inliers])
    inliers = np.abs(pts @ normal + offset) < threshold
    if viewpoint is not None:
        vp = np.asarray(viewpoint, dtype=np.float64).reshape(-1)
        if vp.shape != (3,) or not np.isfinite(vp).all():
            raise PerceptionError(
                f"viewpoint is {np.asarray(viewpoint).tolist()}; expected a finite (3,) camera "
                "position in metres"
            )
        up = vp @ normal + offset >= 0
    else:
        dist = pts[~inliers] @ normal + offset
        up = (dist > 0).sum() >= (dist < 0).sum()
    if not up:
        normal, offset = -normal, -offset
    return TableFit(plane=Plane(normal=normal, offset=offset), inliers=inliers)


#: Above this many points over the table, :func:`object_cluster` links each point to its
#: :data:`CLUSTER_NEIGHBOURS` nearest within the radius instead of to every point within it
#: (a 500,000-point object has billions of such pairs: the clusters of a cloud are the same,
#: bar a bridge of single points, and memory stays linear).
EXACT_CLUSTER_POINTS = 100_000
CLUSTER_NEIGHBOURS = 32


def _near_pairs(tree: cKDTree, radius: float) -> np.ndarray:
    """(p, 2) int: each point of ``tree`` paired with its :data:`CLUSTER_NEIGHBOURS` nearest
    others within ``radius``."""
    distance, index = tree.query(tree.data, k=CLUSTER_NEIGHBOURS + 1, distance_upper_bound=radius)
    rows = np.repeat(np.arange(tree.n), CLUSTER_NEIGHBOURS + 1).reshape(distance.shape)
    keep = np.isfinite(distance) & (index != rows)
    return np.column_stack([rows[keep], index[keep]])


def object_cluster(
    points: np.ndarray,
    plane: Plane,
    *,
    min_height: float = 0.008,
    radius: float = 0.01,
    max_height: float | None = None,
) -> np.ndarray:
    """Indices of the object: the largest connected cluster of points above the table.

    points : (n, 3) float, metres, the cloud's frame.
    plane : the table (normal pointing up).
    min_height : metres; points at most this high above the plane count as table.
    radius : metres; points closer than this are connected (about twice the point spacing;
        above :data:`EXACT_CLUSTER_POINTS` points, each to its :data:`CLUSTER_NEIGHBOURS`
        nearest within it).
    max_height : metres; points higher than this are dropped first (None keeps all).

    Returns (m,) int indices into ``points``, ascending. Raises :class:`PerceptionError` when
    no point stands above the table or a parameter is not positive.
    """
    pts = as_points(points, "cloud")
    for name, value in (("min_height", min_height), ("radius", radius)):
        if not value > 0:
            raise PerceptionError(f"{name} is {value}; expected a positive distance in metres")
    height = plane.signed_distance(pts)
    above = height > min_height
    if max_height is not None:
        above &= height <= max_height
    candidates = np.flatnonzero(above)
    if candidates.size == 0:
        raise PerceptionError(
            f"no point of the cloud ({pts.shape[0]} points) is more than {min_height} m above "
            f"the table (highest: {float(height.max()):.4f} m); expected an object on the table"
        )
    m = candidates.size
    tree = cKDTree(pts[candidates])
    if m <= EXACT_CLUSTER_POINTS:
        pairs = tree.query_pairs(radius, output_type="ndarray")
    else:  # every pair within radius of a dense cloud would not fit in memory
        pairs = _near_pairs(tree, radius)
    graph = coo_matrix((np.ones(len(pairs), dtype=np.int8), (pairs[:, 0], pairs[:, 1])), (m, m))
    _, labels = connected_components(graph, directed=False)
    largest = np.argmax(np.bincount(labels))
    return candidates[labels == largest]

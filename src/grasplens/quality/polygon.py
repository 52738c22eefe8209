"""The grasp polygon of 2-D contact points: distinct points, counter-clockwise order, angles, area.

:func:`grasp_polygon` keeps the distinct contact points (duplicates within ``1e-9`` times the
largest absolute coordinate dropped, first occurrence kept) and orders them counter-clockwise by
angle about their vertex mean; the other functions give what the visual metrics measure on it
(collinearity, interior angles, shoelace area) and check 2-D inputs. Plain functions of
``(n, 2)`` float arrays in one frame and unit (m in the table plane, or px). Not for the
metrics' definitions and reasons (:mod:`grasplens.quality.visual`) nor for merging a finger's
contacts (:mod:`grasplens.quality.finger_centroids`).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from grasplens._small_arrays import max_, norm
from grasplens.errors import QualityError

__all__ = [
    "PAIRWISE_MAX",
    "as_point",
    "as_points",
    "distinct_points",
    "grasp_polygon",
    "interior_angles_deg",
    "is_collinear",
    "order_ccw",
    "shoelace_area",
    "vertex_mean",
]

# Relative tolerance for duplicate contacts and for collinearity (singular-value ratio).
_TOL = 1e-9
_TINY = np.finfo(float).tiny
#: Up to this many points (or fingers) a plain pairwise loop is quicker than sorting and
#: binning; the simulator's grasps (a few fingers each) stay on it.
PAIRWISE_MAX = 16


def as_points(points: Any, name: str = "points") -> np.ndarray:
    """``points`` as an (n, 2) float array (an empty input gives (0, 2)); QualityError else."""
    try:
        arr = np.asarray(points, dtype=float)
    except (TypeError, ValueError) as exc:
        raise QualityError(f"{name} must be numeric (n, 2) coordinates; got {points!r}") from exc
    if arr.size == 0:
        return np.zeros((0, 2))
    if arr.ndim != 2 or arr.shape[1] != 2:
        raise QualityError(
            f"{name} must have shape (n, 2); got {arr.shape} (project 3D points onto the "
            "table plane first)"
        )
    return arr


def as_point(point: Any, name: str) -> np.ndarray:
    """``point`` as a (2,) float array; QualityError naming ``name`` else."""
    try:
        arr = np.asarray(point, dtype=float)
    except (TypeError, ValueError) as exc:
        raise QualityError(f"{name} must be a numeric (2,) point; got {point!r}") from exc
    if arr.shape != (2,):
        raise QualityError(f"{name} must have shape (2,); got {arr.shape}")
    return arr


def distinct_points(pts: np.ndarray) -> np.ndarray:
    """Rows of finite ``pts`` without duplicates (first occurrence kept, finger order).

    A point is dropped when it lies within the tolerance of a point kept before it. A few
    points (a simulated grasp's fingers) are compared pairwise; more are binned in a grid, so
    a point is compared only with the kept points in the cells around it: O(n log n), with the
    same comparisons and so the same result as the pairwise loop.
    """
    if len(pts) == 0:
        return pts
    tol = _TOL * max(float(max_(np.abs(pts), axis=None)), _TINY)
    if len(pts) > PAIRWISE_MAX:
        return pts[_first_distinct(pts, tol)]
    kept: list[np.ndarray] = []
    for p in pts:
        for q in kept:
            if not norm(p - q) > tol:
                break
        else:
            kept.append(p)
    return np.array(kept)


# 8 neighbours of a grid cell, as offsets of its (x, y) cell index.
_NEIGHBOURS = [(dx, dy) for dx in (-1, 0, 1) for dy in (-1, 0, 1) if (dx, dy) != (0, 0)]


def _first_distinct(pts: np.ndarray, tol: float) -> np.ndarray:
    """(n,) bool, True for the points :func:`distinct_points` keeps; pts (n, 2) finite, tol > 0.

    Cells are 2·tol wide: a pair within tol (even after rounding) lies in the same or in
    adjacent cells, and |coordinate| / (2·tol) ≤ 5e8 fits an int64 index. A point with no other
    point in its 3 × 3 block is kept and drops nothing (almost every point of real input); only
    the others go through the pairwise rule, each against the kept points of its block (at most
    a few per cell, since kept points are more than tol apart).
    """
    cells = np.floor(pts / (2.0 * tol)).astype(np.int64)
    # One int64 key per cell: both indices shifted to [0, 2**31) and packed.
    key = ((cells[:, 0] + 2**30) << 31) + (cells[:, 1] + 2**30)
    used, inverse, counts = np.unique(key, return_inverse=True, return_counts=True)
    crowded = counts[inverse.ravel()] > 1
    for dx, dy in _NEIGHBOURS:
        other = key + ((dx << 31) + dy)
        at = np.minimum(np.searchsorted(used, other), len(used) - 1)
        crowded |= used[at] == other
    keep = np.ones(len(pts), dtype=bool)
    if not crowded.any():
        return keep
    xs, ys = cells[:, 0].tolist(), cells[:, 1].tolist()
    grid: dict[tuple[int, int], list[int]] = {}
    for i in np.flatnonzero(crowded).tolist():
        p, cx, cy = pts[i], xs[i], ys[i]
        block = [
            j for dx in (-1, 0, 1) for dy in (-1, 0, 1) for j in grid.get((cx + dx, cy + dy), ())
        ]
        # The pairwise loop's test; the kept points it would also meet are all farther than tol.
        if any(not norm(p - pts[j]) > tol for j in block):
            keep[i] = False
        else:
            grid.setdefault((cx, cy), []).append(i)
    return keep


def is_collinear(pts: np.ndarray) -> bool:
    """True when (n ≥ 2) distinct points lie on one line (relative singular-value test)."""
    s = np.linalg.svd(pts - pts.mean(axis=0), compute_uv=False)
    return bool(s[-1] <= _TOL * s[0])


def vertex_mean(pts: np.ndarray) -> np.ndarray:
    """(2,) float: the mean of (n, 2) points, n ≥ 1, independent of their order."""
    # fsum is exactly rounded, so the mean (and every angle about it) does not depend on the
    # input order: points on one ray from the mean then tie exactly and sort by distance.
    xs, ys = pts.T.tolist()  # floats from lists: quicker than from array rows
    return np.array([math.fsum(xs), math.fsum(ys)]) / len(pts)


def order_ccw(pts: np.ndarray) -> np.ndarray:
    """(n, 2) distinct points sorted counter-clockwise by angle about their vertex mean, points
    on one ray from it by distance."""
    centred = pts - vertex_mean(pts)
    angle = np.arctan2(centred[:, 1], centred[:, 0])
    dist = np.hypot(centred[:, 0], centred[:, 1])
    return pts[np.lexsort((dist, angle))]


def grasp_polygon(points: Any) -> np.ndarray:
    """The grasp polygon: distinct contact points ordered counter-clockwise about their mean.

    points : (n, 2) float, contact points in finger order (m or px, one frame).

    Returns (m, 2) float, m ≤ n; empty (0, 2) for no points.

    Raises
    ------
    QualityError
        ``points`` is not (n, 2) numeric or contains NaN/inf.
    """
    pts = as_points(points)
    if not np.isfinite(pts).all():
        raise QualityError(f"points must be finite; got {pts.tolist()}")
    return order_ccw(distinct_points(pts))


def interior_angles_deg(poly: np.ndarray) -> np.ndarray:
    """Interior angles (degrees, in (0, 360)) of a simple counter-clockwise polygon."""
    prev = np.roll(poly, 1, axis=0) - poly
    nxt = np.roll(poly, -1, axis=0) - poly
    # The interior lies to the left of a CCW boundary: turn from the next edge to the previous.
    cross = nxt[:, 0] * prev[:, 1] - nxt[:, 1] * prev[:, 0]
    dot = (nxt * prev).sum(axis=1)
    return np.degrees(np.arctan2(cross, dot)) % 360.0


def shoelace_area(poly: np.ndarray) -> float:
    """Signed area of an (n, 2) polygon (shoelace): > 0 counter-clockwise, input unit squared."""
    x, y = poly[:, 0], poly[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))

"""The object's size: the minimum-area rectangle of its footprint and its height above the table.

:func:`min_area_rectangle` finds the smallest rectangle around 2-D points by rotating calipers on
their convex hull (Freeman and Shapira: the best rectangle has one side on a hull edge, so the
calipers visit each edge once). :func:`object_box` applies it to an object cluster's footprint on
the table plane and adds the height above the table, giving the box the planner reports and the
"too big for the hand" flag. Not for oriented boxes in 3-D (the box stands on the table).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import ConvexHull, QhullError

from grasplens.perception.clouds import PerceptionError, as_points
from grasplens.perception.table import Plane

__all__ = ["ObjectBox", "min_area_rectangle", "object_box"]

# Relative spread below which points count as collinear (second singular value / first).
_COLLINEAR_RTOL = 1e-9


def _wrap_half_turn(angle: float) -> float:
    """Angle of an undirected axis, in (-pi/2, pi/2]."""
    a = (angle + np.pi / 2) % np.pi - np.pi / 2
    return float(np.pi / 2 if a <= -np.pi / 2 + 1e-15 else a)


def _segment_rectangle(pts: np.ndarray) -> tuple[np.ndarray, tuple[float, float], float]:
    """The zero-width rectangle of (nearly) collinear points: their segment."""
    center = pts.mean(axis=0)
    _, _, vt = np.linalg.svd(pts - center, full_matrices=False)
    axis = vt[0]
    proj = (pts - center) @ axis
    lo, hi = float(proj.min()), float(proj.max())
    if hi - lo == 0.0:
        return center, (0.0, 0.0), 0.0
    mid = center + axis * (lo + hi) / 2
    return mid, (hi - lo, 0.0), _wrap_half_turn(float(np.arctan2(axis[1], axis[0])))


def min_area_rectangle(
    points_xy: np.ndarray,
) -> tuple[np.ndarray, tuple[float, float], float]:
    """The smallest-area rectangle enclosing 2-D points, by rotating calipers.

    points_xy : (n, 2) float, metres, any 2-D frame.

    Returns ``(center_xy, (length, width), angle)``: the centre (2,) in the same frame, the side
    lengths with ``length >= width``, and the angle of the length side from the x-axis in
    radians, in (-pi/2, pi/2]. Collinear points (including one or two distinct points) give
    their segment, ``width == 0`` (one point: both sides 0, angle 0). Raises
    :class:`PerceptionError` for a wrong shape, no points, or non-finite values.
    """
    try:
        pts = np.asarray(points_xy, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise PerceptionError(
            f"points_xy cannot be read as numbers ({exc}); expected (n, 2) floats in metres"
        ) from exc
    if pts.ndim != 2 or pts.shape[1] != 2:
        raise PerceptionError(f"points_xy has shape {pts.shape}; expected (n, 2) in metres")
    if pts.shape[0] == 0:
        raise PerceptionError("points_xy has 0 points; expected at least one")
    if not np.isfinite(pts).all():
        raise PerceptionError("points_xy has NaN or inf values; expected finite coordinates")
    centered = pts - pts.mean(axis=0)
    s = np.linalg.svd(centered, compute_uv=False)
    if s[0] == 0.0 or s[1] <= _COLLINEAR_RTOL * s[0]:
        return _segment_rectangle(pts)
    try:
        hull = ConvexHull(pts)
    except QhullError:  # nearly collinear beyond the SVD test: Qhull sees no area
        return _segment_rectangle(pts)
    v = pts[hull.vertices]  # counter-clockwise for 2-D hulls
    h = v.shape[0]
    edges = np.roll(v, -1, axis=0) - v
    theta = np.unwrap(np.arctan2(edges[:, 1], edges[:, 0]))  # increasing, spans one turn

    def support(direction_offset: float) -> np.ndarray:
        # The calipers: the hull vertex farthest along the direction theta_i + offset - pi/2
        # lies between the edges whose angles bracket theta_i + offset (edge angles increase
        # counter-clockwise), so all four calipers are found at once by binary search.
        target = theta + direction_offset
        target = theta[0] + (target - theta[0]) % (2 * np.pi)
        return np.searchsorted(theta, target, side="left") % h

    e = edges / np.linalg.norm(edges, axis=1, keepdims=True)  # along each edge
    n = np.column_stack([-e[:, 1], e[:, 0]])  # inward normal (hull is counter-clockwise)
    far_e = np.einsum("ij,ij->i", v[support(np.pi / 2)] - v, e)
    near_e = np.einsum("ij,ij->i", v[support(3 * np.pi / 2)] - v, e)
    height = np.einsum("ij,ij->i", v[support(np.pi)] - v, n)
    extent = far_e - near_e
    i = int(np.argmin(extent * height))
    center = v[i] + e[i] * (far_e[i] + near_e[i]) / 2 + n[i] * height[i] / 2
    angle = float(np.arctan2(e[i, 1], e[i, 0]))
    length, width = float(extent[i]), float(height[i])
    if width > length:
        length, width = width, length
        angle += np.pi / 2
    return center, (length, width), _wrap_half_turn(angle)


@dataclass(frozen=True)
class ObjectBox:
    """An object's box standing on the table, in the cloud's frame.

    center : (3,) float, metres, the box's centre (half its height above the table).
    size : (length, width, height), metres; length >= width are the footprint's sides, height
        the highest point above the table plane.
    yaw : radians in (-pi/2, pi/2], the length side's angle in the table plane, measured from
        the cloud's x-axis projected on the table (for a horizontal table, the usual yaw).
    axes : (3, 3) float, rows: the length, width and up (table normal) directions.
    too_big : True when the width exceeds the hand's ``max_span`` (the hand cannot close
        around the footprint's narrower side); such an object is reported, not planned.
    """

    center: np.ndarray
    size: tuple[float, float, float]
    yaw: float
    axes: np.ndarray
    too_big: bool


def object_box(points: np.ndarray, plane: Plane, *, max_span: float | None = None) -> ObjectBox:
    """The minimum-area footprint box of an object cluster standing on the table.

    points : (n, 3) float, metres, the cloud's frame (the object cluster, table removed).
    plane : the table, its normal pointing up (towards the object).
    max_span : metres, the hand's widest opening; None never flags.

    The points are projected on the table plane, :func:`min_area_rectangle` gives length,
    width and yaw, and the height is the largest distance above the plane.
    """
    pts = as_points(points, "object points")
    if max_span is not None and not (
        isinstance(max_span, int | float | np.integer | np.floating) and max_span > 0
    ):
        raise PerceptionError(f"max_span is {max_span}; expected a positive hand span in metres")
    u, w = plane.basis()
    up = plane.normal
    origin = -plane.offset * up  # the plane's point nearest the frame's origin
    rel = pts - origin
    xy = np.column_stack([rel @ u, rel @ w])
    center_xy, (length, width), angle = min_area_rectangle(xy)
    height = float(max((rel @ up).max(), 0.0))
    along = np.cos(angle) * u + np.sin(angle) * w
    across = np.cross(up, along)
    center = origin + center_xy[0] * u + center_xy[1] * w + up * height / 2
    return ObjectBox(
        center=center,
        size=(length, width, height),
        yaw=angle,
        axes=np.vstack([along, across, up]),
        too_big=bool(max_span is not None and width > max_span),
    )

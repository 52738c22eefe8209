"""Visual grasp metrics on the 2D grasp polygon (seed 000): regularity Q1, centre-of-mass
distance Q2 and area Q3.

Inputs are 2D: contact points one per finger (several contacts on one finger are first merged
by :func:`finger_centroids`), the object's contour and its centre of mass, all in one frame and
one unit — metres in the table plane for simulation (the view from below), pixels for images
(see :mod:`grasplens.quality.annotations`). Definitions (DESIGN "Visual metrics"):

- Grasp polygon: the distinct contact points (duplicates within ``1e-9`` times the largest
  absolute coordinate dropped, first occurrence kept) ordered counter-clockwise by their angle
  about their vertex mean; points on one ray from it are ordered by distance. The mean lies
  inside the hull of non-collinear points, so this order is a simple, star-shaped polygon — but
  not necessarily a convex one.
- Q1 = 1 − (1/θmax) Σ|θi − θref|, θi the interior angles in degrees, θref = 180(n−2)/n,
  θmax = (n−2)(180 − θref) + 2θref, n the number of polygon vertices. θi is the true interior
  angle of that simple polygon, so a non-convex order has a reflex angle (> 180°) and Q1 can
  then drop below 0 (θmax is the deviation of the degenerate line, the worst *convex* case);
  it is not clipped. Two distinct contacts or collinear ones: Q1 = 0 (the degenerate polygon);
  fewer than two distinct contacts: NaN.
- Q2 = 1 − ‖p − p_c‖ / d_max, p the centre of mass, p_c the vertex mean of the distinct contact
  points (not the polygon's area centroid; DESIGN says "the centroid of the contact points"),
  d_max the largest distance from p to the contour. The farthest point of a polygon's boundary
  from any point is one of its vertices, so d_max is the max over the contour's vertices (a
  plain point set works too). Q2 = 1 when p_c = p; contacts outside the contour can make it < 0.
- Q3 = area of the grasp polygon (shoelace), in the input's unit squared: m² from simulation,
  px² from images. 0 for fewer than three distinct contacts or collinear ones.

Cost: O(n log n) for n contacts and O(k) for k contour vertices; :func:`finger_centroids`
O(m log m) for m contacts. Any NaN in an input makes the metrics that use it NaN. The scalar
functions raise :class:`QualityError` for wrong shapes; :func:`visual_quality` and
:func:`visual_metrics` never raise for one grasp: a bad or degenerate grasp gets NaN (or the
defined 0) and a ``reason``.
Not for 3D wrench-based quality (:mod:`grasplens.quality.analytic`) nor reading annotation files.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from grasplens._small_arrays import all_, max_, norm
from grasplens.errors import QualityError

if TYPE_CHECKING:
    import pandas as pd

__all__ = [
    "VISUAL_COLUMNS",
    "VisualQuality",
    "finger_centroids",
    "grasp_polygon",
    "q1_regularity",
    "q2_centroid_distance",
    "q3_area",
    "visual_metrics",
    "visual_quality",
]

#: Columns of :func:`visual_metrics`.
VISUAL_COLUMNS: tuple[str, ...] = ("q1", "q2", "q3", "n_contacts", "reason")

# Relative tolerance for duplicate contacts and for collinearity (singular-value ratio).
_TOL = 1e-9
_TINY = np.finfo(float).tiny
# Up to this many points (or fingers) a plain pairwise loop is quicker than sorting and binning;
# the simulator's grasps (a few fingers each) stay on it.
_PAIRWISE_MAX = 16


@dataclass(frozen=True)
class VisualQuality:
    """Visual metrics of one grasp; see the module docstring for the definitions.

    q1 : regularity of the grasp polygon (1 regular, 0 degenerate); NaN if undefined.
    q2 : centre-of-mass distance metric (1 when the contacts' centroid is the centre of mass).
    q3 : grasp polygon area, input unit squared.
    n_contacts : contact points given (before removing duplicates).
    reason : None when every metric is regular, else why one is NaN or degenerate.
    """

    q1: float
    q2: float
    q3: float
    n_contacts: int
    reason: str | None = None


def _as_points(points: Any, name: str = "points") -> np.ndarray:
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


def _as_point(point: Any, name: str) -> np.ndarray:
    try:
        arr = np.asarray(point, dtype=float)
    except (TypeError, ValueError) as exc:
        raise QualityError(f"{name} must be a numeric (2,) point; got {point!r}") from exc
    if arr.shape != (2,):
        raise QualityError(f"{name} must have shape (2,); got {arr.shape}")
    return arr


def _distinct(pts: np.ndarray) -> np.ndarray:
    """Rows of finite ``pts`` without duplicates (first occurrence kept, finger order).

    A point is dropped when it lies within the tolerance of a point kept before it. A few
    points (a simulated grasp's fingers) are compared pairwise; more are binned in a grid, so
    a point is compared only with the kept points in the cells around it: O(n log n), with the
    same comparisons and so the same result as the pairwise loop.
    """
    if len(pts) == 0:
        return pts
    tol = _TOL * max(float(max_(np.abs(pts), axis=None)), _TINY)
    if len(pts) > _PAIRWISE_MAX:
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
    """(n,) bool, True for the points :func:`_distinct` keeps; pts (n, 2) finite, tol > 0.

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


def _collinear(pts: np.ndarray) -> bool:
    """True when (n ≥ 2) distinct points lie on one line (relative singular-value test)."""
    s = np.linalg.svd(pts - pts.mean(axis=0), compute_uv=False)
    return bool(s[-1] <= _TOL * s[0])


def _mean(pts: np.ndarray) -> np.ndarray:
    # fsum is exactly rounded, so the mean (and every angle about it) does not depend on the
    # input order: points on one ray from the mean then tie exactly and sort by distance.
    xs, ys = pts.T.tolist()  # floats from lists: quicker than from array rows
    return np.array([math.fsum(xs), math.fsum(ys)]) / len(pts)


def _order_ccw(pts: np.ndarray) -> np.ndarray:
    centred = pts - _mean(pts)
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
    pts = _as_points(points)
    if not np.isfinite(pts).all():
        raise QualityError(f"points must be finite; got {pts.tolist()}")
    return _order_ccw(_distinct(pts))


class _Contacts:
    """(n, 2) contact points and what the metrics derive from them, each worked out once and
    only when first needed: Q1, Q2 and Q3 of one grasp start from the same distinct points.
    (Plain properties: functools.cached_property takes a lock, too slow for a few points.)"""

    def __init__(self, pts: np.ndarray):
        self.pts = pts
        self.finite = bool(all_(np.isfinite(pts), axis=None))
        self._distinct: np.ndarray | None = None
        self._flat: bool | None = None
        self._polygon: np.ndarray | None = None

    @property
    def distinct(self) -> np.ndarray:
        """The points without duplicates (finite points only)."""
        if self._distinct is None:
            self._distinct = _distinct(self.pts)
        return self._distinct

    @property
    def flat(self) -> bool:
        """Fewer than three distinct points or collinear ones: the degenerate polygon."""
        if self._flat is None:
            self._flat = len(self.distinct) < 3 or _collinear(self.distinct)
        return self._flat

    @property
    def polygon(self) -> np.ndarray:
        """The grasp polygon (see :func:`grasp_polygon`) of a non-flat grasp."""
        if self._polygon is None:
            self._polygon = _order_ccw(self.distinct)
        return self._polygon


def _interior_angles_deg(poly: np.ndarray) -> np.ndarray:
    """Interior angles (degrees, in (0, 360)) of a simple counter-clockwise polygon."""
    prev = np.roll(poly, 1, axis=0) - poly
    nxt = np.roll(poly, -1, axis=0) - poly
    # The interior lies to the left of a CCW boundary: turn from the next edge to the previous.
    cross = nxt[:, 0] * prev[:, 1] - nxt[:, 1] * prev[:, 0]
    dot = (nxt * prev).sum(axis=1)
    return np.degrees(np.arctan2(cross, dot)) % 360.0


def _shoelace(poly: np.ndarray) -> float:
    x, y = poly[:, 0], poly[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))


def _q1(c: _Contacts) -> tuple[float, str | None]:
    if not c.finite:
        return math.nan, "contacts contain NaN or inf"
    n = len(c.distinct)
    if n < 2:
        return math.nan, f"{n} distinct contact(s): Q1 needs at least 2"
    if c.flat:
        return 0.0, f"{n} distinct contacts are collinear: degenerate polygon, Q1 = Q3 = 0"
    theta = _interior_angles_deg(c.polygon)
    theta_ref = 180.0 * (n - 2) / n
    theta_max = (n - 2) * (180.0 - theta_ref) + 2.0 * theta_ref
    q1 = 1.0 - np.abs(theta - theta_ref).sum() / theta_max
    # theta_max bounds the deviation of convex polygons only; a reflex angle of a non-convex
    # ordering can exceed it, and such a polygon is no better than the degenerate line: 0.
    return float(max(0.0, q1)), None


def _q3(c: _Contacts) -> tuple[float, str | None]:
    if len(c.pts) == 0:
        return math.nan, "no contacts"
    if not c.finite:
        return math.nan, "contacts contain NaN or inf"
    if c.flat:
        return 0.0, None  # the degenerate polygon; _q1 gives the reason
    return abs(_shoelace(c.polygon)), None


def _q2(c: _Contacts, com: np.ndarray, contour: np.ndarray) -> tuple[float, str | None]:
    if len(c.pts) == 0:
        return math.nan, "no contacts"
    if len(contour) == 0:
        return math.nan, "empty contour"
    if not c.finite:
        return math.nan, "contacts contain(s) NaN or inf"
    for name, arr in (("centre of mass", com), ("contour", contour)):
        if not all_(np.isfinite(arr), axis=None):
            return math.nan, f"{name} contain(s) NaN or inf"
    # The largest of np.linalg.norm(contour - com, axis=1), which is sqrt(add.reduce(x * x,
    # axis=1)): sqrt is monotonic, so one sqrt of the largest sum gives the same bits.
    offset = contour - com
    d_max = math.sqrt(max_(np.add.reduce(offset * offset, axis=1)))
    if d_max == 0.0:
        return math.nan, "contour collapses onto the centre of mass (d_max = 0)"
    p_c = _mean(c.distinct)
    return float(1.0 - norm(com - p_c) / d_max), None


def q1_regularity(points: Any) -> float:
    """Regularity Q1 of the grasp polygon (module docstring for the definition).

    points : (n, 2) float, contact points in any order (m or px).

    Returns 1 for a regular polygon, 0 for two distinct contacts or collinear ones, < 0 only
    for a non-convex polygon; NaN for fewer than two distinct contacts or non-finite input.

    Raises
    ------
    QualityError
        ``points`` is not (n, 2) numeric.
    """
    return _q1(_Contacts(_as_points(points)))[0]


def q2_centroid_distance(points: Any, com: Any, contour: Any) -> float:
    """Centre-of-mass distance metric Q2 = 1 − ‖p − p_c‖ / d_max.

    points : (n, 2) float, contact points; p_c is the mean of the distinct ones.
    com : (2,) float, the object's centre of mass p, same frame and unit.
    contour : (k, 2) float, the object's contour polygon vertices (or any boundary point set);
        d_max is the largest distance from p to them.

    Returns 1 when p_c = p; NaN for no contacts, an empty contour, d_max = 0 or non-finite input.

    Raises
    ------
    QualityError
        An argument has the wrong shape or is not numeric.
    """
    contacts = _Contacts(_as_points(points))
    return _q2(contacts, _as_point(com, "com"), _as_points(contour, "contour"))[0]


def q3_area(points: Any) -> float:
    """Area Q3 of the grasp polygon: m² for simulation input, px² for image input.

    points : (n, 2) float, contact points in any order.

    Returns 0 for fewer than three distinct contacts or collinear ones; NaN for no contacts or
    non-finite input.

    Raises
    ------
    QualityError
        ``points`` is not (n, 2) numeric.
    """
    return _q3(_Contacts(_as_points(points)))[0]


def visual_quality(points: Any, com: Any = None, contour: Any = None) -> VisualQuality:
    """Q1, Q2 and Q3 of one grasp; never raises.

    points : (n, 2) float, contact points. com : (2,) float or None. contour : (k, 2) float or
    None. Without ``com`` or ``contour`` Q2 is NaN with a reason. A malformed argument gives
    NaN for the metrics that need it and its reason.
    """
    try:
        pts = _as_points(points)
    except QualityError as exc:
        return VisualQuality(math.nan, math.nan, math.nan, 0, f"invalid contacts: {exc}")
    if com is None or contour is None:
        return _quality(_Contacts(pts), no_q2="no centre of mass" if com is None else "no contour")
    try:
        com, contour = _as_point(com, "com"), _as_points(contour, "contour")
    except QualityError as exc:
        return _quality(_Contacts(pts), no_q2=f"Q2: {exc}")
    return _quality(_Contacts(pts), com, contour)


def visual_quality_unchecked(
    points: np.ndarray, com: np.ndarray, contour: np.ndarray
) -> VisualQuality:
    """:func:`visual_quality` of arrays known to be well formed, without checking them: for a
    caller that built them itself (a simulation trial, which needs microseconds per grasp).

    points : (n, 2) float, n ≥ 1. com : (2,) float. contour : (k, 2) float.
    """
    return _quality(_Contacts(points), com, contour)


def _quality(
    contacts: _Contacts,
    com: np.ndarray | None = None,
    contour: np.ndarray | None = None,
    no_q2: str | None = None,
) -> VisualQuality:
    """The metrics of valid arrays; ``no_q2`` is why Q2 is NaN when com or contour is missing."""
    q1, r1 = _q1(contacts)
    q3, r3 = _q3(contacts)
    q2, r2 = (math.nan, no_q2) if no_q2 is not None else _q2(contacts, com, contour)
    reasons = [r for r in (r1, r3, r2) if r is not None]
    return VisualQuality(q1, q2, q3, len(contacts.pts), "; ".join(dict.fromkeys(reasons)) or None)


def visual_metrics(
    points_list: Sequence[Any],
    com_list: Sequence[Any] | None = None,
    contour_list: Sequence[Any] | None = None,
) -> pd.DataFrame:
    """:func:`visual_quality` of many grasps as a DataFrame with :data:`VISUAL_COLUMNS`.

    points_list : n grasps' (m_i, 2) contact points.
    com_list : n (2,) centres of mass, or None (then Q2 is NaN); an item may be None.
    contour_list : n (k_i, 2) contours, or None; an item may be None.

    One row per grasp in input order; a bad grasp (wrong shape, NaN, too few contacts) gets NaN
    metrics and its ``reason`` (None when regular).

    Raises
    ------
    QualityError
        The three lists have different lengths (a whole-batch error).
    """
    import pandas as pd

    n = len(points_list)
    for name, seq in (("com_list", com_list), ("contour_list", contour_list)):
        if seq is not None and len(seq) != n:
            raise QualityError(f"{name} has {len(seq)} items; expected {n}, one per grasp")
    coms = [None] * n if com_list is None else list(com_list)
    contours = [None] * n if contour_list is None else list(contour_list)
    rows = [visual_quality(p, c, k) for p, c, k in zip(points_list, coms, contours, strict=True)]
    out = pd.DataFrame(
        {
            "q1": pd.Series([r.q1 for r in rows], dtype=float),
            "q2": pd.Series([r.q2 for r in rows], dtype=float),
            "q3": pd.Series([r.q3 for r in rows], dtype=float),
            "n_contacts": pd.Series([r.n_contacts for r in rows], dtype="Int64"),
            # object dtype keeps None (regular grasp) apart from a text reason.
            "reason": pd.Series([r.reason for r in rows], dtype=object),
        }
    )
    return out


def finger_centroids(points: Any, forces: Any, fingers: Any) -> np.ndarray:
    """One contact point per finger: the force-weighted centroid of that finger's contacts.

    points : (m, d) float, d = 2 or 3, contact points (m or px, one frame).
    forces : (m,) float contact force magnitudes (N), or (m, k) force vectors (their norms
        are the weights). A finger whose total force is 0 gets the plain mean of its contacts.
    fingers : (m,) int or str, the finger each contact belongs to (e.g. ``contact_finger``).

    Returns (f, d) float, one row per finger in ``numpy.unique(fingers)`` order (ascending
    finger index), ready for the metrics here (after projecting 3D points to 2D).

    Raises
    ------
    QualityError
        Points or forces are not numeric, shapes disagree, d is not 2 or 3, or forces are
        negative or not finite.
    """
    try:
        pts = np.asarray(points, dtype=float)
    except (TypeError, ValueError) as exc:
        raise QualityError(f"points must be a numeric (m, 2) or (m, 3) array: {exc}") from exc
    try:
        f = np.asarray(forces, dtype=float)
    except (TypeError, ValueError) as exc:
        raise QualityError(f"forces must be a numeric (m,) or (m, k) array: {exc}") from exc
    labels = np.asarray(fingers)
    if pts.ndim != 2 or pts.shape[1] not in (2, 3):
        raise QualityError(f"points must have shape (m, 2) or (m, 3); got {pts.shape}")
    m = len(pts)
    if f.ndim == 2:
        f = np.linalg.norm(f, axis=1)
    if f.shape != (m,) or labels.shape != (m,):
        raise QualityError(
            f"forces {f.shape} and fingers {labels.shape} must have one entry per contact ({m},)"
        )
    if not np.isfinite(f).all() or (f < 0).any():
        raise QualityError(f"forces must be finite and non-negative; got {f.tolist()}")
    return _centroids(pts, f, labels, np.unique(labels))


def finger_centroids_unchecked(
    points: np.ndarray, forces: np.ndarray, fingers: np.ndarray
) -> np.ndarray:
    """:func:`finger_centroids` of arrays known to be well formed, without checking them: for a
    caller that built them itself (a simulation trial, which needs microseconds per grasp).

    points : (m, d) float. forces : (m,) float, finite, ≥ 0. fingers : (m,) int.
    """
    # sorted(set()) of ints is numpy.unique's order, without its generality's overhead.
    return _centroids(points, forces, fingers, sorted(set(fingers.tolist())))


def _centroids(pts: np.ndarray, f: np.ndarray, labels: np.ndarray, unique) -> np.ndarray:
    """finger_centroids of valid arrays; ``unique``: the distinct labels in output order."""
    if len(unique) > _PAIRWISE_MAX and not (labels.dtype.kind == "f" and np.isnan(labels).any()):
        return _centroids_sorted(pts, f, labels, unique)
    out = np.empty((len(unique), pts.shape[1]))
    for i, lab in enumerate(unique):
        sel = labels == lab
        w = f[sel]
        # np.add.reduce is what ndarray.sum calls, without its Python wrapper.
        total = np.add.reduce(w)
        if total == 0:
            out[i] = pts[sel].mean(axis=0)
        else:
            out[i] = np.add.reduce(w[:, None] * pts[sel], 0) / total
    return out


def _centroids_sorted(pts: np.ndarray, f: np.ndarray, labels: np.ndarray, unique) -> np.ndarray:
    """:func:`_centroids` of many fingers in O(m log m) instead of one pass per finger.

    A stable sort groups each finger's contacts in their input order, so every centroid reduces
    the same numbers in the same order as ``labels == lab`` selects them: the same bits. (NaN
    labels, which equal nothing, stay with :func:`_centroids`.)
    """
    order = np.argsort(labels, kind="stable")
    ordered = labels[order]
    starts = np.searchsorted(ordered, unique, side="left").tolist()
    ends = np.searchsorted(ordered, unique, side="right").tolist()
    out = np.empty((len(unique), pts.shape[1]))
    for i, (a, b) in enumerate(zip(starts, ends, strict=True)):
        sel = order[a:b]
        w = f[sel]
        total = np.add.reduce(w)
        if total == 0:
            out[i] = pts[sel].mean(axis=0)
        else:
            out[i] = np.add.reduce(w[:, None] * pts[sel], 0) / total
    return out

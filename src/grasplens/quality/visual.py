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
  angle of that simple polygon, so a non-convex order has a reflex angle (> 180°) and the
  formula can then drop below 0 (θmax is the deviation of the degenerate line, the worst
  *convex* case); Q1 is clipped at 0 there, since such a polygon is no better than the line,
  so Q1 lies in [0, 1]. Two distinct contacts or collinear ones: Q1 = 0 (the degenerate
  polygon); fewer than two distinct contacts: NaN.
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
The polygon's geometry (distinct points, order, angles, area) is
:mod:`grasplens.quality.polygon`, merging contacts per finger
:mod:`grasplens.quality.finger_centroids`; this module defines the metrics and their reasons.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from grasplens._small_arrays import all_, max_, norm
from grasplens.errors import QualityError
from grasplens.quality.finger_centroids import finger_centroids, finger_centroids_unchecked
from grasplens.quality.polygon import (
    as_point,
    as_points,
    distinct_points,
    grasp_polygon,
    interior_angles_deg,
    is_collinear,
    order_ccw,
    shoelace_area,
    vertex_mean,
)

if TYPE_CHECKING:
    import pandas as pd

# grasp_polygon and finger_centroids live in polygon / finger_centroids; they stay importable
# from here.
__all__ = [
    "VISUAL_COLUMNS",
    "VisualQuality",
    "finger_centroids",
    "finger_centroids_unchecked",
    "grasp_polygon",
    "q1_regularity",
    "q2_centroid_distance",
    "q3_area",
    "visual_metrics",
    "visual_quality",
]

#: Columns of :func:`visual_metrics`.
VISUAL_COLUMNS: tuple[str, ...] = ("q1", "q2", "q3", "n_contacts", "reason")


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
            self._distinct = distinct_points(self.pts)
        return self._distinct

    @property
    def flat(self) -> bool:
        """Fewer than three distinct points or collinear ones: the degenerate polygon."""
        if self._flat is None:
            self._flat = len(self.distinct) < 3 or is_collinear(self.distinct)
        return self._flat

    @property
    def polygon(self) -> np.ndarray:
        """The grasp polygon (see :func:`grasp_polygon`) of a non-flat grasp."""
        if self._polygon is None:
            self._polygon = order_ccw(self.distinct)
        return self._polygon


def _q1(c: _Contacts) -> tuple[float, str | None]:
    if not c.finite:
        return math.nan, "contacts contain NaN or inf"
    n = len(c.distinct)
    if n < 2:
        return math.nan, f"{n} distinct contact(s): Q1 needs at least 2"
    if c.flat:
        return 0.0, f"{n} distinct contacts are collinear: degenerate polygon, Q1 = Q3 = 0"
    theta = interior_angles_deg(c.polygon)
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
    return abs(shoelace_area(c.polygon)), None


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
    p_c = vertex_mean(c.distinct)
    return float(1.0 - norm(com - p_c) / d_max), None


def q1_regularity(points: Any) -> float:
    """Regularity Q1 of the grasp polygon (module docstring for the definition).

    points : (n, 2) float, contact points in any order (m or px).

    Returns a value in [0, 1]: 1 for a regular polygon, 0 for two distinct contacts, collinear
    ones, or a non-convex polygon whose raw value would be negative (clipped); NaN for fewer
    than two distinct contacts or non-finite input.

    Raises
    ------
    QualityError
        ``points`` is not (n, 2) numeric.
    """
    return _q1(_Contacts(as_points(points)))[0]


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
    contacts = _Contacts(as_points(points))
    return _q2(contacts, as_point(com, "com"), as_points(contour, "contour"))[0]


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
    return _q3(_Contacts(as_points(points)))[0]


def visual_quality(points: Any, com: Any = None, contour: Any = None) -> VisualQuality:
    """Q1, Q2 and Q3 of one grasp; never raises.

    points : (n, 2) float, contact points. com : (2,) float or None. contour : (k, 2) float or
    None. Without ``com`` or ``contour`` Q2 is NaN with a reason. A malformed argument gives
    NaN for the metrics that need it and its reason.
    """
    try:
        pts = as_points(points)
    except QualityError as exc:
        return VisualQuality(math.nan, math.nan, math.nan, 0, f"invalid contacts: {exc}")
    if com is None or contour is None:
        return _quality(_Contacts(pts), no_q2="no centre of mass" if com is None else "no contour")
    try:
        com, contour = as_point(com, "com"), as_points(contour, "contour")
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
    r2: str | None
    if no_q2 is not None:
        q2, r2 = math.nan, no_q2
    else:
        assert com is not None and contour is not None, "no_q2 says why either is missing"
        q2, r2 = _q2(contacts, com, contour)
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

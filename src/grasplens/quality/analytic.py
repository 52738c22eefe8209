"""Classic analytic grasp quality from stored contacts: grasp matrix, its singular values, the
grasp wrench space (GWS) and the Ferrari-Canny epsilon.

Conventions (every function here):

- Contact points ``p_i`` are metres in the object frame and are taken relative to the centre of
  mass ``c`` (object frame, e.g. :attr:`grasplens.objects.model.ObjectModel.com`).
- Normals ``n_i`` are unit vectors pointing from the finger INTO the object (the database's
  ``contact_normal``), i.e. the direction a pushing finger applies force.
- Contact frame ``R_i = [t1, t2, n]`` (columns, right-handed): ``a = e_x`` if ``|n_x| < 0.9``
  else ``e_y``; ``t1 = normalise(a - (a·n) n)``; ``t2 = n × t1``.
- Point contact with Coulomb friction ``mu``, the cone linearised with ``k`` edges
  ``f_ij = n_i + mu (cos θ_j t1 + sin θ_j t2)``, ``θ_j = 2πj/k``: each edge has unit normal
  component (the stored contact forces are not used).
- Wrench ``w = [f; (p - c) × f / r]``: the torque is divided by ``r`` so force and torque have
  the same unit. ``r`` defaults to the largest distance of the grasp's contacts from ``c``
  (pass the object's radius, e.g. the max vertex distance from ``c``, to compare grasps of one
  object on a common scale).
- GWS = convex hull of the union of all contacts' cone-edge wrenches (Ferrari & Canny's L1,
  "sum of normal forces ≤ 1" variant). Epsilon = radius of the largest origin-centred ball in
  it = min over hull facets of the origin's distance to the facet; 0 when the origin is not
  strictly inside (not force closure). Volume = the 6D hull's volume.
- Grasp matrix ``G`` (6 × 3m) maps the contact-frame forces ``(f_t1, f_t2, f_n)`` of the m
  contacts to the object wrench, with the same torque scale ``1/r``. ``sigma_min`` is its 6th
  singular value (0 when rank < 6, e.g. fewer than two contacts), isotropy = sigma_min/sigma_max.

Degenerate inputs (no contacts, too few or coplanar wrenches, Qhull failures) give 0 for epsilon
and volume with a ``reason``, never an exception; the batch function never raises for one row.
Not for simulation-based quality (outcomes live in the database) nor image metrics.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from scipy.spatial import ConvexHull, QhullError

from grasplens.errors import QualityError

if TYPE_CHECKING:
    import pandas as pd

__all__ = [
    "DEFAULT_FRICTION",
    "DEFAULT_N_EDGES",
    "METRIC_COLUMNS",
    "AnalyticQuality",
    "QualityError",
    "analytic_quality",
    "contact_frames",
    "cone_wrenches",
    "grasp_matrix",
    "gws_metrics",
    "quality_table",
]

#: Coulomb friction coefficient assumed between finger pads and object.
DEFAULT_FRICTION = 0.5
#: Edges of the linearised friction cone.
DEFAULT_N_EDGES = 8
#: Metric columns of :func:`quality_table`, besides ``force_closure`` and ``reason``.
METRIC_COLUMNS: tuple[str, ...] = ("epsilon", "gws_volume", "sigma_min", "isotropy")

# Relative tolerance for rank tests and "origin strictly inside" (times the wrench scale ~1).
_TOL = 1e-9


@dataclass(frozen=True)
class AnalyticQuality:
    """Analytic metrics of one grasp; see the module docstring for conventions.

    epsilon : Ferrari-Canny L1 epsilon (dimensionless with the 1/r torque scale); 0 if not
        force closure or degenerate.
    gws_volume : 6D volume of the GWS hull; 0 if degenerate.
    sigma_min, isotropy : of the grasp matrix; NaN without contacts.
    force_closure : the origin is strictly inside the GWS.
    reason : why a metric is 0 or NaN (None when all are regular).
    """

    epsilon: float
    gws_volume: float
    sigma_min: float
    isotropy: float
    force_closure: bool
    reason: str | None = None


def _as_contacts(points_obj: Any, normals_obj: Any, com_obj: Any) -> tuple[np.ndarray, ...]:
    p = np.asarray(points_obj, dtype=float)
    n = np.asarray(normals_obj, dtype=float)
    c = np.asarray(com_obj, dtype=float)
    if p.size == 0:
        p = p.reshape(0, 3)
    if n.size == 0:
        n = n.reshape(0, 3)
    if p.ndim != 2 or p.shape[1] != 3:
        raise QualityError(f"contact points have shape {p.shape}; expected (m, 3), metres")
    if n.shape != p.shape:
        raise QualityError(
            f"contact normals have shape {n.shape}; expected {p.shape} like the points"
        )
    if c.shape != (3,):
        raise QualityError(f"centre of mass has shape {c.shape}; expected (3,), metres")
    if not (np.isfinite(p).all() and np.isfinite(n).all() and np.isfinite(c).all()):
        raise QualityError("contact points, normals or centre of mass hold NaN or inf")
    norms = np.linalg.norm(n, axis=1)
    if np.any(norms < 1e-12):
        raise QualityError(f"contact normal(s) {np.flatnonzero(norms < 1e-12).tolist()} are zero")
    return p, n / norms[:, None], c


def contact_frames(normals_obj: np.ndarray) -> np.ndarray:
    """Contact frames ``[t1, t2, n]`` (as columns) of unit normals.

    normals_obj : (m, 3) float, unit, object frame, pointing into the object.
    Returns (m, 3, 3) float: right-handed rotations with third column ``n``.
    """
    n = np.asarray(normals_obj, dtype=float).reshape(-1, 3)
    a = np.where((np.abs(n[:, 0]) < 0.9)[:, None], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0])
    t1 = a - np.sum(a * n, axis=1, keepdims=True) * n
    t1 /= np.linalg.norm(t1, axis=1, keepdims=True)
    t2 = np.cross(n, t1)
    return np.stack([t1, t2, n], axis=2)


def _radius(p: np.ndarray, c: np.ndarray, radius: float | None) -> float:
    if radius is not None:
        if not (math.isfinite(radius) and radius > 0):
            raise QualityError(f"torque radius {radius!r}; expected a positive length, metres")
        return float(radius)
    r = float(np.max(np.linalg.norm(p - c, axis=1))) if len(p) else 0.0
    # All contacts at the centre of mass: no torque arm to normalise by; any scale gives 0 torque.
    return r if r > 0 else 1.0


def _skew(v: np.ndarray) -> np.ndarray:
    """(..., 3) -> (..., 3, 3) cross-product matrices: skew(a) @ b = a × b."""
    z = np.zeros(v.shape[:-1])
    x, y, w = v[..., 0], v[..., 1], v[..., 2]
    return np.stack(
        [np.stack([z, -w, y], -1), np.stack([w, z, -x], -1), np.stack([-y, x, z], -1)], -2
    )


def grasp_matrix(
    points_obj: np.ndarray,
    normals_obj: np.ndarray,
    com_obj: np.ndarray,
    *,
    radius: float | None = None,
) -> np.ndarray:
    """Grasp matrix of m point contacts with friction.

    points_obj : (m, 3) float, metres, object frame.
    normals_obj : (m, 3) float, unit, object frame, into the object.
    com_obj : (3,) float, metres, object frame.
    radius : torque scale r, metres (default: max contact distance from ``com_obj``).

    Returns (6, 3m) float: columns ``3i..3i+2`` are ``[R_i; skew(p_i - c) R_i / r]``, so
    ``G @ f`` is the wrench ``[force; torque / r]`` of contact-frame forces ``f``.

    Raises
    ------
    QualityError
        Wrong shapes, non-finite values, a zero normal or a non-positive radius.
    """
    p, n, c = _as_contacts(points_obj, normals_obj, com_obj)
    r = _radius(p, c, radius)
    frames = contact_frames(n)  # (m, 3, 3)
    torque = _skew(p - c) @ frames / r
    blocks = np.concatenate([frames, torque], axis=1)  # (m, 6, 3)
    return blocks.transpose(1, 0, 2).reshape(6, 3 * len(p))


def cone_wrenches(
    points_obj: np.ndarray,
    normals_obj: np.ndarray,
    com_obj: np.ndarray,
    *,
    mu: float = DEFAULT_FRICTION,
    n_edges: int = DEFAULT_N_EDGES,
    radius: float | None = None,
) -> np.ndarray:
    """The wrenches of every contact's friction-cone edges (unit normal component).

    Arguments as :func:`grasp_matrix`; ``mu`` >= 0 the friction coefficient, ``n_edges`` >= 1.
    Returns (m * n_edges, 6) float: ``[f; (p - c) × f / r]``, contact-major order.
    """
    p, n, c = _as_contacts(points_obj, normals_obj, com_obj)
    _check_cone(mu, n_edges)
    g = grasp_matrix(p, n, c, radius=radius)
    theta = 2.0 * np.pi * np.arange(n_edges) / n_edges
    edges = np.stack([mu * np.cos(theta), mu * np.sin(theta), np.ones(n_edges)], axis=1)
    blocks = g.reshape(6, len(p), 3)  # (6, m, 3): contact i's 6 x 3 block
    return np.einsum("rmj,kj->mkr", blocks, edges).reshape(-1, 6)


def _check_cone(mu: float, n_edges: int) -> None:
    if not (math.isfinite(mu) and mu >= 0):
        raise QualityError(f"friction coefficient mu={mu!r}; expected a finite value >= 0")
    if isinstance(n_edges, bool) or not isinstance(n_edges, (int, np.integer)) or n_edges < 1:
        raise QualityError(f"n_edges={n_edges!r}; expected an integer >= 1 (e.g. 8)")


def gws_metrics(
    wrenches: np.ndarray, *, qhull_options: str | None = None
) -> tuple[float, float, bool, str | None]:
    """Epsilon, volume and force closure of the convex hull of a wrench set.

    wrenches : (N, 6) float, ``[force; torque / r]``.
    qhull_options : passed to :class:`scipy.spatial.ConvexHull` (e.g. ``"QJ"`` to joggle
        near-degenerate input); default scipy's.

    Returns ``(epsilon, volume, force_closure, reason)``; degenerate sets (fewer than 7 affinely
    independent wrenches, Qhull errors) give ``(0.0, 0.0, False, reason)``.
    """
    w = np.asarray(wrenches, dtype=float).reshape(-1, 6)
    if len(w) < 7:
        return 0.0, 0.0, False, f"{len(w)} wrench(es); a 6D hull needs at least 7"
    scale = max(float(np.max(np.abs(w))), 1.0)
    rank = int(np.linalg.matrix_rank(w - w.mean(axis=0), tol=_TOL * scale * len(w)))
    if rank < 6:
        return 0.0, 0.0, False, f"degenerate wrench set: spans {rank} of 6 dimensions"
    try:
        hull = ConvexHull(w, qhull_options=qhull_options)
    except (QhullError, ValueError) as exc:
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        return 0.0, 0.0, False, f"qhull failed: {first}"
    volume = float(hull.volume)
    # equations: unit outward normal a and offset b with a·x + b <= 0 inside, so the origin's
    # distance to a facet's plane is -b.
    offsets = hull.equations[:, -1]
    distance = float(-np.max(offsets))
    if distance <= _TOL * scale:
        return 0.0, volume, False, "not force closure: the origin is not strictly inside the GWS"
    return distance, volume, True, None


def analytic_quality(
    points_obj: np.ndarray,
    normals_obj: np.ndarray,
    com_obj: np.ndarray,
    *,
    mu: float = DEFAULT_FRICTION,
    n_edges: int = DEFAULT_N_EDGES,
    radius: float | None = None,
    qhull_options: str | None = None,
) -> AnalyticQuality:
    """All analytic metrics of one grasp (see the module docstring for the conventions).

    points_obj : (m, 3) float, metres, object frame.
    normals_obj : (m, 3) float, unit, object frame, from the finger into the object.
    com_obj : (3,) float, metres, object frame.
    mu, n_edges : friction coefficient and cone edges.
    radius : torque scale r, metres; default the max contact distance from ``com_obj``.

    Raises
    ------
    QualityError
        Invalid arrays or parameters (the batch :func:`quality_table` records these as reasons).
    """
    p, n, c = _as_contacts(points_obj, normals_obj, com_obj)
    _check_cone(mu, n_edges)
    if len(p) == 0:
        return AnalyticQuality(0.0, 0.0, math.nan, math.nan, False, "no contacts")
    g = grasp_matrix(p, n, c, radius=radius)
    sigma = np.linalg.svd(g, compute_uv=False)
    sigma_min = float(sigma[5]) if len(sigma) >= 6 else 0.0
    isotropy = sigma_min / float(sigma[0]) if sigma[0] > 0 else 0.0
    w = cone_wrenches(p, n, c, mu=mu, n_edges=n_edges, radius=radius)
    eps, vol, closure, reason = gws_metrics(w, qhull_options=qhull_options)
    return AnalyticQuality(eps, vol, sigma_min, isotropy, closure, reason)


def _lookup(value: Any, obj: str, what: str) -> Any:
    if isinstance(value, Mapping):
        if obj not in value:
            raise QualityError(f"no {what} for object {obj!r}; given for {sorted(value)}")
        return value[obj]
    return value


def _stack3(cell: Any) -> np.ndarray:
    if cell is None or (isinstance(cell, float) and math.isnan(cell)):
        raise QualityError("contacts not recorded (null)")
    rows = list(cell)
    if not rows:
        return np.zeros((0, 3))
    return np.stack([np.asarray(r, dtype=float) for r in rows])


_PASS_COLUMNS = ("hypothesis_id", "object", "gripper", "preshape", "context", "outcome")


def quality_table(
    df: pd.DataFrame,
    com_obj: np.ndarray | Mapping[str, np.ndarray],
    *,
    mu: float = DEFAULT_FRICTION,
    n_edges: int = DEFAULT_N_EDGES,
    radius: float | Mapping[str, float] | None = None,
    qhull_options: str | None = None,
) -> pd.DataFrame:
    """:func:`analytic_quality` of every trial of a database, as a DataFrame.

    df : trials as from :func:`grasplens.database.read`, with ``contact_pos`` and
        ``contact_normal`` (and ``object`` when ``com_obj`` or ``radius`` is a mapping).
    com_obj : (3,) float, metres, object frame, for every row; or ``{object name: (3,)}``.
    radius : torque scale, metres: one value, ``{object name: value}``, or None (per-grasp
        max contact distance from the centre of mass).

    Returns a frame with ``df``'s index, the key columns of ``df`` that exist
    (hypothesis_id, object, gripper, preshape, context, outcome), ``n_contacts``, the
    :data:`METRIC_COLUMNS`, ``force_closure`` and ``reason`` (None when regular). A row whose
    contacts are missing or invalid gets NaN metrics and its reason; no row makes it raise.

    Raises
    ------
    QualityError
        ``df`` lacks the contact columns, or ``mu``/``n_edges`` are invalid (whole-batch errors).
    """
    import pandas as pd

    missing = [c for c in ("contact_pos", "contact_normal") if c not in df.columns]
    if missing:
        raise QualityError(f"trials table lacks column(s) {missing}; read it with contacts")
    _check_cone(mu, n_edges)
    has_object = "object" in df.columns
    records = []
    for i, (pos, nrm) in enumerate(zip(df["contact_pos"], df["contact_normal"], strict=True)):
        obj = str(df["object"].iloc[i]) if has_object else ""
        try:
            p, n = _stack3(pos), _stack3(nrm)
            com = _lookup(com_obj, obj, "centre of mass")
            r = _lookup(radius, obj, "torque radius")
            q = analytic_quality(
                p, n, com, mu=mu, n_edges=n_edges, radius=r, qhull_options=qhull_options
            )
            rec = (len(p), q.epsilon, q.gws_volume, q.sigma_min, q.isotropy, q.force_closure)
            records.append((*rec, q.reason))
        except (QualityError, ValueError, np.linalg.LinAlgError) as exc:
            records.append((pd.NA, *([math.nan] * 4), False, f"invalid contacts: {exc}"))
    cols = ["n_contacts", *METRIC_COLUMNS, "force_closure", "reason"]
    out = pd.DataFrame.from_records(records, columns=cols, index=df.index)
    out["n_contacts"] = out["n_contacts"].astype("Int64")
    # object dtype keeps None (regular row) apart from a text reason; from_records makes it NaN.
    out["reason"] = pd.Series([r[-1] for r in records], index=df.index, dtype=object)
    keep = [c for c in _PASS_COLUMNS if c in df.columns]
    return pd.concat([df[keep], out], axis=1)

"""Candidate grasp points and their score s(p) = w1·t(p) + w2·v(p) (seed 002, step 2).

Candidates are the points of the kept (palm-sized) regions of an object cluster. Each gets three
terms, all in [0, 1]:

- the **task term** (:func:`task_term`): ``handover`` is 1 at one end of the object's long axis
  (from :func:`grasplens.perception.object_box`) and falls linearly to 0 at the other end, which
  stays free for the person taking the object; ``explore`` is the height above the table over
  the object's height, so the top scores 1 and the foot 0;
- the **edge term** (:func:`edge_term`): the distance d of a point to its region's edge, as
  min(d / ``edge_scale``, 1) with ``edge_scale`` = :data:`EDGE_SCALE` (2 cm). d is the smaller of
  the distance to the border of the region's convex hull in its tangent plane (the region's two
  principal directions) and the distance to the nearest object point of another label (another
  region or no region): the last visible part of a surface and the strips between faces have
  unreliable normals, so the hand keeps away from them;
- the **learned term** (:func:`learned_term`): v(p), the LS-SVM's prediction of grasp success
  from the point's curvature, clipped to [0, 1]; without a model, the neutral prior
  :data:`NEUTRAL_PRIOR` = 0.5 for every point (it then does not change the ranking).

t(p) = task term x edge term, and s(p) = w1·t(p) + w2·v(p) with the weights of
:class:`ScoreWeights` (defaults w1 = 0.7, w2 = 0.3: the paper chose its weights "empirically, on
the basis of the user's needs"; with w1 + w2 = 1, s is in [0, 1]). The best n candidates are
taken greedily by score, each at least ``min_separation`` (1 cm) from the ones before, so the n
points the arm is tried on are not n neighbours of one pixel. Not for choosing the hand pose
(:mod:`grasplens.planning.ik`) nor for learning v (:mod:`grasplens.learn.lssvm`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from scipy.spatial import ConvexHull, QhullError, cKDTree

from grasplens.errors import PlanningError
from grasplens.perception import ObjectBox

if TYPE_CHECKING:
    from grasplens.learn.lssvm import LSSVMRegressor

__all__ = [
    "DEFAULT_WEIGHTS",
    "EDGE_SCALE",
    "NEUTRAL_PRIOR",
    "TASKS",
    "Candidates",
    "ScoreWeights",
    "edge_distance",
    "edge_term",
    "learned_term",
    "score_candidates",
    "task_term",
]

#: The tasks :func:`task_term` knows.
TASKS = ("handover", "explore")
#: v(p) without a learned model: every curvature is as good as any other.
NEUTRAL_PRIOR = 0.5
#: m: a point this far or farther from its region's edge gets the full edge term.
EDGE_SCALE = 0.02


@dataclass(frozen=True)
class ScoreWeights:
    """The weights of s(p) = task · t(p) + learned · v(p); both >= 0, not both 0."""

    task: float = 0.7
    learned: float = 0.3

    def __post_init__(self) -> None:
        values = (self.task, self.learned)
        if not all(np.isfinite(v) and v >= 0 for v in values) or sum(values) <= 0:
            raise PlanningError(
                f"score weights task={self.task!r}, learned={self.learned!r}; expected two "
                "finite numbers >= 0, not both 0 (the defaults are 0.7 and 0.3)"
            )


#: The default weights (w1 = 0.7, w2 = 0.3).
DEFAULT_WEIGHTS = ScoreWeights()


@dataclass(frozen=True, eq=False)
class Candidates:
    """The best candidates, best first (k <= n of them).

    indices : (k,) int, into the object points the scores were computed on.
    points : (k, 3) float, m, the cloud's frame. normals : (k, 3) unit, outward (to the camera).
    curvature : (k,) float. region : (k,) int, the region label of each.
    score : (k,) float, s(p). task, edge, learned : (k,) float in [0, 1], the terms.
    end : (3,) float, m, the long-axis end ``handover`` prefers (None for ``explore``).
    """

    indices: np.ndarray
    points: np.ndarray
    normals: np.ndarray
    curvature: np.ndarray
    region: np.ndarray
    score: np.ndarray
    task: np.ndarray
    edge: np.ndarray
    learned: np.ndarray
    end: np.ndarray | None

    def __len__(self) -> int:
        return int(self.indices.size)

    def to_dicts(self) -> list[dict[str, Any]]:
        """One JSON-ready mapping per candidate, best first."""
        return [
            {
                "point": self.points[i].tolist(),
                "normal": self.normals[i].tolist(),
                "curvature": float(self.curvature[i]),
                "score": float(self.score[i]),
                "region": int(self.region[i]),
                "task_term": float(self.task[i]),
                "edge_term": float(self.edge[i]),
                "learned_term": float(self.learned[i]),
            }
            for i in range(len(self))
        ]


def _hull_distance(xy: np.ndarray) -> np.ndarray:
    """(m,) m: distance of 2-D points to the border of their convex hull (0 if it has no area)."""
    try:
        hull = ConvexHull(xy)
    except (QhullError, ValueError):
        return np.zeros(xy.shape[0])
    # equations: unit outward normal and offset per edge, n · x + c <= 0 inside; for a convex
    # polygon the distance of an inside point to the border is the smallest of -(n · x + c).
    inside = -(xy @ hull.equations[:, :2].T + hull.equations[:, 2])
    return np.clip(inside.min(axis=1), 0.0, None)


def edge_distance(points: np.ndarray, labels: np.ndarray) -> np.ndarray:
    """Each point's distance to the edge of its region: (n,) float, m; inf for label -1.

    points : (n, 3) float, m, the object's points. labels : (n,) int, regions (-1: none). The
    distance is the smaller of the distance to the region's convex-hull border in its tangent
    plane and the distance to the nearest point of another label (see the module docstring).
    """
    pts = np.asarray(points, dtype=np.float64)
    labels = np.asarray(labels)
    out = np.full(pts.shape[0], np.inf)
    for region in np.unique(labels[labels >= 0]):
        members = labels == region
        local = pts[members]
        centered = local - local.mean(axis=0)
        _, _, vt = np.linalg.svd(centered, full_matrices=False)
        d = _hull_distance(centered @ vt[:2].T) if local.shape[0] >= 3 else np.zeros(len(local))
        others = pts[~members]
        if others.shape[0]:
            near, _ = cKDTree(others).query(local, k=1)
            d = np.minimum(d, near)
        out[members] = d
    return out


def edge_term(distance: np.ndarray, edge_scale: float = EDGE_SCALE) -> np.ndarray:
    """min(distance / edge_scale, 1): (n,) in [0, 1]; distance (n,) m, edge_scale m > 0."""
    if not (np.isfinite(edge_scale) and edge_scale > 0):
        raise PlanningError(f"edge_scale is {edge_scale!r}; expected a positive distance in m")
    return np.clip(np.asarray(distance, dtype=np.float64) / edge_scale, 0.0, 1.0)


def _preferred_end(box: ObjectBox, toward: np.ndarray | None) -> np.ndarray:
    """The unit long-axis direction pointing at the end ``handover`` prefers."""
    axis = np.asarray(box.axes[0], dtype=np.float64)
    if toward is None:
        return axis
    t = np.asarray(toward, dtype=np.float64).reshape(-1)
    if t.shape != (3,) or not np.isfinite(t).all():
        raise PlanningError(
            f"toward is {np.asarray(toward).tolist()}; expected a finite (3,) point in metres "
            "(e.g. the arm's base position)"
        )
    return axis if (t - box.center) @ axis >= 0 else -axis


def task_term(
    points: np.ndarray, box: ObjectBox, task: str, *, toward: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray | None]:
    """The task's preference for each point: ((n,) float in [0, 1], the preferred end or None).

    points : (n, 3) float, m, the cloud's frame. box : the object's box.
    task : ``handover``: (1 + a) / 2 with a in [-1, 1] the position along the long axis from the
        far end (-1) to the preferred one (+1); the preferred end is the one nearer ``toward``
        ((3,) m, e.g. the arm's base: the robot holds the end nearer itself and offers the far
        one), the +``box.axes[0]`` end when ``toward`` is None. ``explore``: height above the
        table / the object's height (the top is preferred).
    Raises :class:`PlanningError` for an unknown task.
    """
    if task not in TASKS:
        raise PlanningError(f"task {task!r} is unknown; expected one of {', '.join(TASKS)}")
    pts = np.asarray(points, dtype=np.float64)
    rel = pts - box.center
    if task == "handover":
        direction = _preferred_end(box, toward)
        half = max(box.size[0] / 2, 1e-9)
        a = np.clip(rel @ direction / half, -1.0, 1.0)
        return (1.0 + a) / 2.0, box.center + direction * half
    height = max(box.size[2], 1e-9)
    return np.clip((rel @ box.axes[2] + height / 2) / height, 0.0, 1.0), None


def learned_term(curvature: np.ndarray, lssvm: LSSVMRegressor | None) -> np.ndarray:
    """v(p): the model's success prediction for each curvature (n,), clipped to [0, 1];
    :data:`NEUTRAL_PRIOR` everywhere when ``lssvm`` is None. The model maps (n, 1) curvature to
    a success measure in [0, 1] (``LSSVMRegressor.fit(curvature[:, None], success)``)."""
    c = np.asarray(curvature, dtype=np.float64).reshape(-1)
    if lssvm is None:
        return np.full(c.shape, NEUTRAL_PRIOR)
    return np.clip(np.asarray(lssvm.predict(c[:, None]), dtype=np.float64), 0.0, 1.0)


def score_candidates(
    points: np.ndarray,
    normals: np.ndarray,
    curvature: np.ndarray,
    labels: np.ndarray,
    box: ObjectBox,
    task: str,
    *,
    kept: np.ndarray | None = None,
    lssvm: LSSVMRegressor | None = None,
    weights: ScoreWeights = DEFAULT_WEIGHTS,
    n: int = 10,
    edge_scale: float = EDGE_SCALE,
    min_separation: float = 0.01,
    toward: np.ndarray | None = None,
) -> Candidates:
    """The best n candidate points of the kept regions, best first.

    points : (N, 3) float, m, the object's points. normals : (N, 3) unit. curvature : (N,).
    labels : (N,) int, every grown region (-1: none), from
        :func:`~grasplens.perception.grow_regions`; the edge distance uses all of them.
    kept : (N,) int, the palm-sized regions (:func:`~grasplens.perception.palm_regions`;
        default ``labels``): the candidates.
    box : the object's box. task : one of :data:`TASKS`. lssvm : the curvature model or None.
    n : how many (fewer when fewer points stand ``min_separation`` m apart).
    Returns :class:`Candidates` (empty when no region is kept).
    """
    if isinstance(n, bool) or not isinstance(n, int | np.integer) or n < 1:
        raise PlanningError(f"n is {n!r}; expected an integer >= 1 (candidates)")
    if not (np.isfinite(min_separation) and min_separation >= 0):
        raise PlanningError(f"min_separation is {min_separation!r}; expected metres >= 0")
    pts = np.asarray(points, dtype=np.float64)
    labels = np.asarray(labels)
    kept_labels = labels if kept is None else np.asarray(kept)
    if labels.shape != (pts.shape[0],) or kept_labels.shape != labels.shape:
        raise PlanningError(
            f"labels have shape {labels.shape} (kept {kept_labels.shape}); expected "
            f"({pts.shape[0]},), one per point"
        )
    t_task, end = task_term(pts, box, task, toward=toward)
    e = edge_term(edge_distance(pts, labels), edge_scale)
    pool = np.flatnonzero(kept_labels >= 0)
    v = learned_term(curvature[pool], lssvm)
    t = t_task[pool] * e[pool]
    s = weights.task * t + weights.learned * v
    chosen: list[int] = []
    if pool.size:
        alive = np.ones(pool.size, dtype=bool)
        tree = cKDTree(pts[pool])
        while len(chosen) < n and alive.any():
            best = int(np.argmax(np.where(alive, s, -np.inf)))
            chosen.append(best)
            alive[best] = False
            if min_separation > 0:
                alive[tree.query_ball_point(pts[pool[best]], min_separation)] = False
    c = np.asarray(chosen, dtype=np.intp)
    idx = pool[c]
    return Candidates(
        indices=idx,
        points=pts[idx],
        normals=np.asarray(normals, dtype=np.float64)[idx],
        curvature=np.asarray(curvature, dtype=np.float64)[idx],
        region=kept_labels[idx].astype(np.intp),
        score=s[c],
        task=t_task[idx],
        edge=e[idx],
        learned=v[c],
        end=end,
    )

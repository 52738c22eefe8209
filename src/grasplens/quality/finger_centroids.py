"""One contact point per finger: the force-weighted centroid of each finger's contacts.

The visual metrics take one point per finger, while a simulated grasp has several contacts on
a finger: :func:`finger_centroids` merges them (checking its inputs), and
:func:`finger_centroids_unchecked` does the same for arrays a simulation trial built itself.
Works on 2-D or 3-D points; O(m log m) for m contacts. Not for the metrics themselves
(:mod:`grasplens.quality.visual`).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from grasplens.errors import QualityError
from grasplens.quality.polygon import PAIRWISE_MAX

__all__ = ["finger_centroids", "finger_centroids_unchecked"]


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


def _centroids(
    pts: np.ndarray, f: np.ndarray, labels: np.ndarray, unique: np.ndarray | list[Any]
) -> np.ndarray:
    """finger_centroids of valid arrays; ``unique``: the distinct labels in output order."""
    if len(unique) > PAIRWISE_MAX and not (labels.dtype.kind == "f" and np.isnan(labels).any()):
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


def _centroids_sorted(
    pts: np.ndarray, f: np.ndarray, labels: np.ndarray, unique: np.ndarray | list[Any]
) -> np.ndarray:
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

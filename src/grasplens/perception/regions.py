"""Smooth surface regions by region growing (PCL's RegionGrowing), and the ones a palm fits on.

:func:`grow_regions` follows PCL's algorithm: points are taken as seeds in ascending curvature;
a region grows from its seed through k-nearest-neighbour links, a neighbour joins when the angle
between its normal and the current point's is below the smoothness threshold (as lines, so
normal flips do not split a surface), and it grows the region further (becomes a seed) only when
its curvature is at most the curvature threshold; regions outside [min_size, max_size] are
dropped. It is vectorised as a graph computation that gives the sequential algorithm's regions
exactly, with one stated difference: the k-NN links are made symmetric (a joins b's region when
either is among the other's k neighbours), so the result does not depend on the order in which
equal-curvature seeds are visited. :func:`palm_regions` keeps the regions whose extent in their
own tangent plane covers a palm. Not for segmenting several objects (see :mod:`.table`).
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from grasplens.perception.clouds import PerceptionError, as_points
from grasplens.perception.normals import _as_neighbors, nearest_neighbors
from grasplens.perception.rectangle import min_area_rectangle

__all__ = ["grow_regions", "palm_regions", "region_extents"]


def _check_fields(pts: np.ndarray, normals: np.ndarray, curvature: np.ndarray) -> None:
    n = pts.shape[0]
    if normals.shape != (n, 3) or not np.isfinite(normals).all():
        raise PerceptionError(
            f"normals have shape {normals.shape}; expected finite ({n}, 3), one per point "
            "(from estimate_normals)"
        )
    if curvature.shape != (n,) or not np.isfinite(curvature).all():
        raise PerceptionError(
            f"curvature has shape {curvature.shape}; expected finite ({n},), one per point "
            "(from estimate_normals)"
        )


def grow_regions(
    points: np.ndarray,
    normals: np.ndarray,
    curvature: np.ndarray,
    *,
    k: int = 16,
    smoothness: float = np.deg2rad(8.0),
    curvature_threshold: float = 0.04,
    min_size: int = 50,
    max_size: int | None = None,
    neighbors: np.ndarray | None = None,
) -> np.ndarray:
    """Segment a cloud into smooth regions by region growing.

    points : (n, 3) float, metres. normals : (n, 3) unit vectors. curvature : (n,) float,
        λ0 / (λ0 + λ1 + λ2) (both from :func:`~grasplens.perception.estimate_normals`).
    k : neighbours per point (ignored when ``neighbors`` is given).
    smoothness : radians; a neighbour joins when the angle between the two normals' lines is
        below it.
    curvature_threshold : a member with curvature at most this grows the region further.
    min_size, max_size : regions with fewer or more points are dropped (None: no upper bound).
    neighbors : (n, k) int from :func:`~grasplens.perception.nearest_neighbors`, to reuse.

    Returns (n,) int labels: 0, 1, ... in the order the regions were grown (region 0's seed has
    the lowest curvature), -1 for points in no kept region.
    """
    pts = as_points(points, "cloud", min_points=3)
    normals = np.asarray(normals, dtype=np.float64)
    curvature = np.asarray(curvature, dtype=np.float64)
    _check_fields(pts, normals, curvature)
    if not (np.isfinite(curvature_threshold) and curvature_threshold >= 0):
        raise PerceptionError(
            f"curvature_threshold is {curvature_threshold}; expected a number >= 0 (curvature "
            "lies in [0, 1/3])"
        )
    for name, size in (("min_size", min_size), ("max_size", max_size)):
        if size is not None and (isinstance(size, bool) or not isinstance(size, int | np.integer)):
            raise PerceptionError(f"{name} is {size!r}; expected an integer number of points")
    if not 0 < smoothness <= np.pi / 2:
        raise PerceptionError(
            f"smoothness is {smoothness} rad; expected an angle in (0, pi/2] (e.g. "
            "numpy.deg2rad(8))"
        )
    if min_size < 1 or (max_size is not None and max_size < min_size):
        raise PerceptionError(
            f"region sizes are min_size={min_size}, max_size={max_size}; expected "
            "1 <= min_size <= max_size"
        )
    n = pts.shape[0]
    idx = nearest_neighbors(pts, min(k, n)) if neighbors is None else _as_neighbors(neighbors, n)
    rows = np.repeat(np.arange(n), idx.shape[1])
    cols = idx.ravel()
    dots = np.abs(np.einsum("ij,ij->i", normals[rows], normals[cols]))
    smooth = (dots >= np.cos(smoothness)) & (rows != cols)
    rows, cols = rows[smooth], cols[smooth]
    grows = curvature <= curvature_threshold
    # Seed order: ascending curvature (stable, so ties go by index).
    order = np.argsort(curvature, kind="stable")
    position = np.empty(n, dtype=np.intp)
    position[order] = np.arange(n)

    # 1. Points that grow a region: the region of a growing seed is everything reachable from it
    # through growing points, i.e. one connected component of the growing points' smooth graph.
    both = grows[rows] & grows[cols]
    graph = coo_matrix((np.ones(int(both.sum()), dtype=np.int8), (rows[both], cols[both])), (n, n))
    _, component = connected_components(graph, directed=False)
    seed_of = np.full(component.max() + 1, n, dtype=np.intp)
    np.minimum.at(seed_of, component[grows], position[grows])  # a region is named by its seed
    label = np.full(n, -1, dtype=np.intp)
    label[grows] = seed_of[component[grows]]

    # 2. Points that do not grow one join the first-grown region with a smooth link to them.
    link = grows[rows] != grows[cols]
    grower = np.where(grows[rows[link]], rows[link], cols[link])
    member = np.where(grows[rows[link]], cols[link], rows[link])
    first = np.full(n, n, dtype=np.intp)
    np.minimum.at(first, member, label[grower])
    joined = first < n
    label[joined] = first[joined]

    # 3. The rest, in ascending curvature, seed regions of themselves and their unlabelled
    # smooth neighbours (none of which grows further). Such a region has at most 1 + its
    # degree points, so the loop runs only when min_size lets one of them survive.
    rest = np.flatnonzero(label < 0)
    if rest.size:
        degree = np.bincount(np.concatenate([rows, cols]), minlength=n)
        if 1 + int(degree[rest].max()) >= min_size:
            adjacency = coo_matrix(
                (np.ones(rows.size, dtype=np.int8), (rows, cols)), (n, n)
            ).tocsr()
            adjacency = (adjacency + adjacency.T).tocsr()
            for seed in rest[np.argsort(position[rest])]:
                if label[seed] >= 0:
                    continue
                nbrs = adjacency.indices[adjacency.indptr[seed] : adjacency.indptr[seed + 1]]
                nbrs = nbrs[label[nbrs] < 0]
                label[seed] = position[seed]
                label[nbrs] = position[seed]

    # Size filter, then number the kept regions in the order they were grown.
    assigned = label >= 0
    seeds, inverse, sizes = np.unique(label[assigned], return_inverse=True, return_counts=True)
    keep = sizes >= min_size
    if max_size is not None:
        keep &= sizes <= max_size
    number = np.full(seeds.size, -1, dtype=np.intp)
    number[keep] = np.arange(int(keep.sum()))
    out = np.full(n, -1, dtype=np.intp)
    out[assigned] = number[inverse]
    return out


def region_extents(points: np.ndarray, labels: np.ndarray) -> np.ndarray:
    """Each region's (length, width) in its own tangent plane.

    points : (n, 3) float, metres. labels : (n,) int, -1 for none (from :func:`grow_regions`).

    The tangent plane is spanned by the region's two principal directions (PCA of its points);
    length >= width are the sides of the minimum-area rectangle of the points projected on it.
    Returns (r, 2) float, metres, row i for label i (r = labels.max() + 1; a label with no
    points gets zeros).
    """
    pts = as_points(points, "cloud")
    labels = np.asarray(labels)
    if labels.shape != (pts.shape[0],) or not np.issubdtype(labels.dtype, np.integer):
        raise PerceptionError(
            f"labels have shape {labels.shape} and dtype {labels.dtype}; expected "
            f"({pts.shape[0]},) integers (from grow_regions)"
        )
    count = int(labels.max()) + 1 if labels.size else 0
    extents = np.zeros((max(count, 0), 2))
    order = np.argsort(labels, kind="stable")
    bounds = np.searchsorted(labels[order], np.arange(count + 1))
    for region in range(count):
        members = pts[order[bounds[region] : bounds[region + 1]]]
        if members.shape[0] == 0:
            continue
        centered = members - members.mean(axis=0)
        _, _, vt = np.linalg.svd(centered, full_matrices=False)
        plane_xy = centered @ vt[:2].T if vt.shape[0] >= 2 else np.zeros((members.shape[0], 2))
        _, (length, width), _ = min_area_rectangle(plane_xy)
        extents[region] = (length, width)
    return extents


def palm_regions(
    points: np.ndarray, labels: np.ndarray, *, palm_size: tuple[float, float]
) -> np.ndarray:
    """Keep only the regions a palm of ``palm_size`` fits on.

    points : (n, 3) float, metres. labels : (n,) int from :func:`grow_regions`.
    palm_size : (length, width) of the palm, metres; a region is kept when its tangent-plane
        rectangle (:func:`region_extents`) is at least as long and as wide, in either order of
        the palm's sides (the palm can turn about the normal).

    Returns (n,) int labels with the dropped regions set to -1 (kept ids are unchanged).
    """
    palm = np.sort(np.asarray(palm_size, dtype=np.float64).reshape(-1))[::-1]
    if palm.shape != (2,) or not (np.isfinite(palm).all() and palm[1] > 0):
        raise PerceptionError(
            f"palm_size is {palm_size}; expected (length, width), two positive lengths in metres"
        )
    extents = region_extents(points, labels)
    fits = (extents[:, 0] >= palm[0]) & (extents[:, 1] >= palm[1])
    out = np.asarray(labels).copy()
    inside = np.flatnonzero(out >= 0)
    out[inside[~fits[out[inside]]]] = -1
    return out

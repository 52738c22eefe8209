"""Region growing (PCL's algorithm) on box and cylinder clouds, and the palm filter."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_array_equal

from grasplens.perception import (
    PerceptionError,
    estimate_normals,
    grow_regions,
    nearest_neighbors,
    palm_regions,
    region_extents,
)

from .conftest import VIEWPOINT, box_points, cylinder_points


def sequential_region_growing(
    normals: np.ndarray,
    curvature: np.ndarray,
    neighbors: np.ndarray,
    *,
    smoothness: float,
    curvature_threshold: float,
    min_size: int,
    max_size: int | None,
) -> np.ndarray:
    """PCL's loop written out point by point (on the symmetrised k-NN links)."""
    n = len(curvature)
    adjacency: list[set[int]] = [set() for _ in range(n)]
    for i, row in enumerate(neighbors):
        for j in row:
            if i != j:
                adjacency[i].add(int(j))
                adjacency[int(j)].add(i)
    label = np.full(n, -1)
    regions: list[list[int]] = []
    for seed in np.argsort(curvature, kind="stable"):
        if label[seed] >= 0:
            continue
        region = len(regions)
        label[seed] = region
        members, queue = [seed], [seed]
        while queue:
            current = queue.pop()
            for nb in sorted(adjacency[current]):
                if label[nb] >= 0 or abs(normals[current] @ normals[nb]) < np.cos(smoothness):
                    continue
                label[nb] = region
                members.append(nb)
                if curvature[nb] <= curvature_threshold:
                    queue.append(nb)
        regions.append(members)
    out = np.full(n, -1)
    kept = 0
    for members in regions:
        if len(members) >= min_size and (max_size is None or len(members) <= max_size):
            out[members] = kept
            kept += 1
    return out


def wavy_cloud(seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A noisy folded sheet: smooth parts, creases and scattered high-curvature points."""
    rng = np.random.default_rng(seed)
    xy = rng.uniform(-0.05, 0.05, size=(600, 2))
    z = 0.01 * np.abs(np.sin(60 * xy[:, 0])) + 0.004 * np.cos(80 * xy[:, 1])
    pts = np.column_stack([xy, z + rng.normal(0, 0.0004, 600)])
    normals, curvature = estimate_normals(pts, k=10, viewpoint=(0.0, 0.0, 1.0))
    return pts, normals, curvature


@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize(
    ("smoothness_deg", "curvature_threshold", "min_size", "max_size"),
    [(10.0, 0.02, 1, None), (15.0, 0.05, 5, 200), (5.0, 1.0, 20, None), (30.0, 0.01, 1, 50)],
)
def test_vectorised_growing_equals_the_sequential_algorithm(
    seed: int,
    smoothness_deg: float,
    curvature_threshold: float,
    min_size: int,
    max_size: int | None,
) -> None:
    pts, normals, curvature = wavy_cloud(seed)
    neighbors = nearest_neighbors(pts, 8)
    settings = dict(
        smoothness=np.deg2rad(smoothness_deg),
        curvature_threshold=curvature_threshold,
        min_size=min_size,
        max_size=max_size,
    )
    got = grow_regions(pts, normals, curvature, neighbors=neighbors, **settings)
    expected = sequential_region_growing(normals, curvature, neighbors, **settings)
    assert_array_equal(got, expected)


def segment(pts: np.ndarray, **kwargs: float) -> np.ndarray:
    normals, curvature = estimate_normals(pts, k=16, viewpoint=VIEWPOINT)
    return grow_regions(pts, normals, curvature, **kwargs)


def purity_and_coverage(labels: np.ndarray, truth: np.ndarray) -> dict[int, tuple[int, float]]:
    """For each true part: (its largest region, the share of the part's points in it)."""
    out = {}
    for part in np.unique(truth):
        mine = labels[(truth == part) & (labels >= 0)]
        region = int(np.bincount(mine).argmax())
        out[int(part)] = (region, float((labels[truth == part] == region).mean()))
    return out


@pytest.mark.parametrize("noise", [0.0, 0.0008])
def test_region_growing_separates_the_visible_faces_of_a_box(noise: float) -> None:
    rng = np.random.default_rng(11)
    pts, face = box_points(rng, size=(0.12, 0.07, 0.09), spacing=0.003, noise=noise)
    assert len(np.unique(face)) == 3  # top and two sides face the camera
    labels = segment(pts)
    parts = purity_and_coverage(labels, face)
    regions = [region for region, _ in parts.values()]
    assert len(set(regions)) == 3, parts  # one region per face, none shared
    for part, (region, coverage) in parts.items():
        assert coverage > 0.75, (part, coverage)  # only the creases' points go unassigned
        members = face[labels == region]
        assert (members == part).mean() > 0.99  # a region never crosses an edge


@pytest.mark.parametrize("noise", [0.0, 0.0008])
def test_region_growing_keeps_a_cylinders_side_as_one_region(noise: float) -> None:
    rng = np.random.default_rng(12)
    pts, part = cylinder_points(rng, radius=0.035, height=0.14, spacing=0.003, noise=noise)
    labels = segment(pts)
    parts = purity_and_coverage(labels, part)
    (side_region, side_share), (top_region, top_share) = parts[0], parts[1]
    assert side_share > 0.85 and top_share > 0.85
    assert side_region != top_region
    assert (part[labels == side_region] == 0).mean() > 0.99


def test_sizes_bound_the_regions() -> None:
    rng = np.random.default_rng(13)
    pts, face = box_points(rng, size=(0.12, 0.07, 0.09), spacing=0.003)
    labels = segment(pts, min_size=1)
    sizes = np.bincount(labels[labels >= 0])
    assert (labels >= 0).all()  # min_size 1 keeps every point in some region
    bounded = segment(pts, min_size=200, max_size=int(np.sort(sizes)[-2]))
    kept = np.bincount(bounded[bounded >= 0])
    assert len(kept) == int(((sizes >= 200) & (sizes <= np.sort(sizes)[-2])).sum())
    assert kept.min() >= 200 and kept.max() <= np.sort(sizes)[-2]


def test_palm_filter_uses_each_regions_extent_in_its_tangent_plane() -> None:
    rng = np.random.default_rng(14)
    pts, face = box_points(rng, size=(0.12, 0.05, 0.09), yaw=0.0, spacing=0.003)
    labels = segment(pts)
    extents = region_extents(pts, labels)
    sizes = {tuple(np.round(e, 2)) for e in extents}
    # top 12 x 5 cm; the visible sides 12 x 9 and 9 x 5 cm (less the creases)
    assert sizes <= {
        (0.12, 0.05),
        (0.12, 0.04),
        (0.11, 0.05),
        (0.12, 0.09),
        (0.11, 0.08),
        (0.12, 0.08),
        (0.09, 0.05),
        (0.08, 0.05),
        (0.09, 0.04),
        (0.08, 0.04),
    }, sizes
    big_palm = palm_regions(pts, labels, palm_size=(0.06, 0.07))  # either order of the sides
    kept = np.unique(big_palm[big_palm >= 0])
    assert len(kept) == 1
    assert np.bincount(face[big_palm == kept[0]]).argmax() in (1, 2)  # the 12 x 9 side
    assert_array_equal(big_palm[big_palm >= 0], labels[big_palm >= 0])  # ids unchanged
    all_kept = palm_regions(pts, labels, palm_size=(0.03, 0.02))
    assert_array_equal(all_kept, labels)
    none = palm_regions(pts, labels, palm_size=(0.2, 0.2))
    assert (none == -1).all()
    assert (palm_regions(pts, none, palm_size=(0.03, 0.02)) == -1).all()


def test_region_errors() -> None:
    pts = np.random.default_rng(0).uniform(size=(40, 3))
    normals, curvature = estimate_normals(pts, k=8)
    with pytest.raises(PerceptionError, match=r"normals have shape \(40, 2\); expected finite"):
        grow_regions(pts, normals[:, :2], curvature)
    with pytest.raises(PerceptionError, match=r"curvature has shape \(39,\); expected finite"):
        grow_regions(pts, normals, curvature[:-1])
    with pytest.raises(PerceptionError, match=r"smoothness is 10 rad; expected an angle"):
        grow_regions(pts, normals, curvature, smoothness=10)
    with pytest.raises(PerceptionError, match=r"min_size=5, max_size=2; expected"):
        grow_regions(pts, normals, curvature, min_size=5, max_size=2)
    with pytest.raises(PerceptionError, match=r"neighbors has shape \(40,\); expected \(40, k\)"):
        grow_regions(pts, normals, curvature, neighbors=np.zeros(40, dtype=int))
    with pytest.raises(PerceptionError, match=r"indices from 0 to 40; expected 0 to 39"):
        grow_regions(pts, normals, curvature, neighbors=np.full((40, 3), 40) * [0, 1, 1])
    with pytest.raises(PerceptionError, match=r"curvature_threshold is nan; expected a number"):
        grow_regions(pts, normals, curvature, curvature_threshold=float("nan"))
    with pytest.raises(PerceptionError, match=r"min_size is 2.5; expected an integer"):
        grow_regions(pts, normals, curvature, min_size=2.5)  # type: ignore[arg-type]
    with pytest.raises(PerceptionError, match=r"cloud has 2 points; expected at least 3"):
        grow_regions(pts[:2], normals[:2], curvature[:2])  # before: "k is 2", k being 16
    labels = np.zeros(40, dtype=int)
    with pytest.raises(PerceptionError, match=r"labels have shape \(39,\) and dtype int64"):
        region_extents(pts, labels[:-1])
    with pytest.raises(PerceptionError, match=r"palm_size is \(0.05, 0\); expected"):
        palm_regions(pts, labels, palm_size=(0.05, 0))

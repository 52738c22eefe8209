"""Synthetic clouds of an object on a table, sampled only where a camera at ``VIEWPOINT`` sees.

Plain generators (imported by the tests) rather than fixtures, so a test chooses sizes and noise.
"""

from __future__ import annotations

import numpy as np

#: Camera position above and in front of the table, metres, the cloud's frame (table at z = 0).
VIEWPOINT = np.array([0.45, -0.25, 0.55])


def table_points(
    rng: np.random.Generator, *, half: float = 0.25, spacing: float = 0.004, noise: float = 0.0
) -> np.ndarray:
    """A square table top at z = 0, (n, 3), jittered grid."""
    g = np.arange(-half, half, spacing)
    x, y = np.meshgrid(g, g)
    pts = np.column_stack([x.ravel(), y.ravel(), np.zeros(x.size)])
    pts[:, :2] += rng.uniform(-spacing / 3, spacing / 3, size=(pts.shape[0], 2))
    pts[:, 2] += rng.normal(0.0, noise, size=pts.shape[0])
    return pts


def _face(
    rng: np.random.Generator, origin: np.ndarray, a: np.ndarray, b: np.ndarray, spacing: float
) -> np.ndarray:
    """Points on the parallelogram origin + s a + t b, s, t in [0, 1], about ``spacing`` apart."""
    na = max(int(np.linalg.norm(a) / spacing), 2)
    nb = max(int(np.linalg.norm(b) / spacing), 2)
    s, t = np.meshgrid((np.arange(na) + 0.5) / na, (np.arange(nb) + 0.5) / nb)
    s = s.ravel() + rng.uniform(-0.3, 0.3, s.size) / na
    t = t.ravel() + rng.uniform(-0.3, 0.3, t.size) / nb
    return origin + np.outer(s, a) + np.outer(t, b)


def box_points(
    rng: np.random.Generator,
    *,
    size: tuple[float, float, float] = (0.12, 0.07, 0.09),
    center_xy: tuple[float, float] = (0.02, -0.01),
    yaw: float = 0.4,
    spacing: float = 0.004,
    noise: float = 0.0,
    viewpoint: np.ndarray = VIEWPOINT,
) -> tuple[np.ndarray, np.ndarray]:
    """The faces of a box standing on z = 0 that face the viewpoint: points (n, 3) and each
    point's face index (n,) (0 top, 1..4 sides)."""
    c, s = np.cos(yaw), np.sin(yaw)
    ex, ey, ez = np.array([c, s, 0.0]), np.array([-s, c, 0.0]), np.array([0.0, 0.0, 1.0])
    length, width, height = size
    base = np.array([*center_xy, 0.0]) - ex * length / 2 - ey * width / 2
    faces = [  # (origin, edge a, edge b, outward normal)
        (base + ez * height, ex * length, ey * width, ez),
        (base, ex * length, ez * height, -ey),
        (base + ey * width, ex * length, ez * height, ey),
        (base, ey * width, ez * height, -ex),
        (base + ex * length, ey * width, ez * height, ex),
    ]
    pts, ids = [], []
    for i, (origin, a, b, normal) in enumerate(faces):
        middle = origin + (a + b) / 2
        if normal @ (viewpoint - middle) <= 0:
            continue
        p = _face(rng, origin, a, b, spacing)
        pts.append(p + np.outer(rng.normal(0.0, noise, p.shape[0]), normal))
        ids.append(np.full(p.shape[0], i))
    return np.vstack(pts), np.concatenate(ids)


def cylinder_points(
    rng: np.random.Generator,
    *,
    radius: float = 0.04,
    height: float = 0.14,
    center_xy: tuple[float, float] = (0.0, 0.0),
    spacing: float = 0.004,
    noise: float = 0.0,
    viewpoint: np.ndarray = VIEWPOINT,
    top: bool = True,
) -> tuple[np.ndarray, np.ndarray]:
    """The visible side and top of an upright cylinder on z = 0: points (n, 3) and a part index
    (n,) (0 side, 1 top)."""
    n_around = int(2 * np.pi * radius / spacing)
    n_up = int(height / spacing)
    phi, z = np.meshgrid(
        np.arange(n_around) * 2 * np.pi / n_around, (np.arange(n_up) + 0.5) * height / n_up
    )
    phi = phi.ravel() + rng.uniform(-0.3, 0.3, phi.size) * 2 * np.pi / n_around
    z = z.ravel()
    normal = np.column_stack([np.cos(phi), np.sin(phi), np.zeros(phi.size)])
    side = np.column_stack([*(np.array(center_xy)[:, None] + radius * normal[:, :2].T), z])
    side = side + normal * rng.normal(0.0, noise, side.shape[0])[:, None]
    visible = np.einsum("ij,ij->i", normal, viewpoint - side) > 0
    pts, ids = [side[visible]], [np.zeros(int(visible.sum()), dtype=int)]
    if top:
        g = np.arange(-radius, radius, spacing)
        x, y = np.meshgrid(g, g)
        disk = np.column_stack([x.ravel(), y.ravel()])
        disk = disk[np.hypot(disk[:, 0], disk[:, 1]) < radius - spacing / 2]
        cap = np.column_stack([disk + center_xy, np.full(disk.shape[0], height)])
        cap[:, 2] += rng.normal(0.0, noise, cap.shape[0])
        pts.append(cap)
        ids.append(np.ones(cap.shape[0], dtype=int))
    return np.vstack(pts), np.concatenate(ids)


def scene(rng: np.random.Generator, object_points: np.ndarray, *, noise: float = 0.0) -> np.ndarray:
    """Table points (outside the object's footprint) plus the object's, shuffled."""
    table = table_points(rng, noise=noise)
    footprint = object_points[:, :2]
    lo, hi = footprint.min(axis=0), footprint.max(axis=0)
    outside = ~((table[:, :2] >= lo).all(axis=1) & (table[:, :2] <= hi).all(axis=1))
    pts = np.vstack([table[outside], object_points])
    return pts[rng.permutation(pts.shape[0])]

"""The meshes of the primitive built-ins (box, cylinder, sphere), in numpy, without trimesh.

A run on a built-in should not wait for trimesh to import (about a quarter of a second; see
README, Performance). These functions build, bit for bit, the vertices and faces that
``trimesh.creation.box``, ``trimesh.creation.cylinder`` (a revolved profile whose duplicated
axis vertices trimesh merges) and ``trimesh.creation.icosphere`` build (trimesh 4-5), so the
sampled hypotheses, the mass properties and every stored result stay those of the trimesh
meshes; tests/test_startup.py compares both for many sizes. Each also returns its convex
hull's vertices (trimesh's ``convex_hull.vertices``: the mesh vertices on the hull, in mesh
order), known from the shape, so no qhull call is needed either. Not for meshes read from
files, nor for the mug or the planar shapes (booleans and triangulations; see
:mod:`grasplens.objects.builtin`).
"""

from __future__ import annotations

import numpy as np

from grasplens.objects.surface import SurfaceMesh, triangle_areas

__all__ = ["box_surface", "cylinder_surface", "icosphere_surface"]

# trimesh's tol.merge: vertices equal to 8 decimals are merged, triangles of smaller area dropped.
_MERGE = 1e-8
_MERGE_DIGITS = 8

# trimesh's unit cube, corner (0, 0, 0) to (1, 1, 1), and its faces (creation.json "box").
_BOX_VERTICES = (
    (0, 0, 0), (0, 0, 1), (0, 1, 0), (0, 1, 1), (1, 0, 0), (1, 0, 1), (1, 1, 0), (1, 1, 1),
)  # fmt: skip
_BOX_FACES = (
    (1, 3, 0), (4, 1, 0), (0, 3, 2), (2, 4, 0), (1, 7, 3), (5, 1, 4),
    (5, 7, 1), (3, 7, 2), (6, 4, 2), (2, 7, 6), (6, 5, 4), (7, 5, 6),
)  # fmt: skip

# trimesh's icosahedron (creation.json "icosahedron"): vertices (+-a, +-b, 0), (0, +-a, +-b),
# (+-b, 0, +-a) on the unit sphere, in its order, and its 20 faces.
_A, _B = 0.5257311121191336, 0.85065080835204
_ICOSAHEDRON_VERTICES = (
    (-_A, _B, 0.0), (_A, _B, 0.0), (-_A, -_B, 0.0), (_A, -_B, 0.0),
    (0.0, -_A, _B), (0.0, _A, _B), (0.0, -_A, -_B), (0.0, _A, -_B),
    (_B, 0.0, -_A), (_B, 0.0, _A), (-_B, 0.0, -_A), (-_B, 0.0, _A),
)  # fmt: skip
_ICOSAHEDRON_FACES = (
    (0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11), (1, 5, 9), (5, 11, 4),
    (11, 10, 2), (10, 7, 6), (7, 1, 8), (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8),
    (3, 8, 9), (4, 9, 5), (2, 4, 11), (6, 2, 10), (8, 6, 7), (9, 8, 1),
)  # fmt: skip


def box_surface(extents: tuple[float, ...]) -> SurfaceMesh:
    """A box of full ``extents`` (3,) metres centred on the origin: 8 vertices, 12 faces.

    Every vertex is on the convex hull.
    """
    vertices = np.array(_BOX_VERTICES, order="C", dtype=np.float64)
    vertices -= 0.5  # as trimesh: the same operations, the same bits
    vertices *= np.asanyarray(extents, dtype=np.float64)
    return SurfaceMesh(vertices, np.array(_BOX_FACES, dtype=np.int64), hull=vertices)


def _merge_vertices(vertices: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """trimesh's merge_vertices: the vertices equal to 8 decimals become one, the first of
    them; vertices stay in the order of their first occurrence and faces are re-indexed."""
    referenced = np.zeros(len(vertices), dtype=bool) if len(faces) else np.ones(len(vertices), bool)
    referenced[faces] = True
    rows = np.round(vertices * (10**_MERGE_DIGITS)).astype(np.int64)[referenced]
    _, first, inverse = np.unique(rows, axis=0, return_index=True, return_inverse=True)
    order = first.argsort()  # unique rows in order of first occurrence
    kept = np.nonzero(referenced)[0][first[order]]
    remap = np.zeros(len(vertices), dtype=np.int64)
    remap[referenced] = order.argsort()[inverse.reshape(-1)]
    return vertices[kept], remap[faces.reshape(-1)].reshape((-1, 3))


def cylinder_surface(radius: float, height: float, sections: int = 64) -> SurfaceMesh:
    """A cylinder along z centred on the origin, as trimesh revolves it: the profile (axis,
    rim, rim, axis) turned ``sections`` times about z, the axis vertices merged into one per
    cap. Every vertex but the two cap centres is on the convex hull.
    """
    half = abs(float(height)) / 2.0
    profile = np.asanyarray([[0, -half], [radius, -half], [radius, half], [0, half]], np.float64)
    theta = np.linspace(0, np.pi * 2.0, sections + 1)
    points = np.column_stack((np.cos(theta), np.sin(theta)))
    per = len(profile)
    vertices = np.column_stack(
        (
            np.tile(points, (1, per)).reshape((-1, 2))
            * np.tile(profile[:, 0], len(points)).reshape((-1, 1)),
            np.tile(profile[:, 1], len(points)),
        )
    )[:-per]  # a full turn: the last copy of the profile is the first
    # Two triangles between neighbouring profile points; those of zero area (at the axis) go.
    single = np.tile(np.array([0, per, 1, 1, per, per + 1]), per - 1).reshape((-1, 3))
    single += np.tile(np.arange(per - 1), (2, 1)).T.reshape((-1, 1))
    single = single[triangle_areas(vertices[single]) > _MERGE]
    offset = np.tile(np.arange(sections) * per, (len(single), 1)).T.reshape((-1, 1))
    faces = (np.tile(single.ravel(), sections).reshape((-1, 3)) + offset) % len(vertices)
    vertices, faces = _merge_vertices(vertices, faces)
    on_axis = (vertices[:, 0] == 0.0) & (vertices[:, 1] == 0.0)
    return SurfaceMesh(vertices, faces, hull=vertices[~on_axis])


def _subdivide(vertices: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """trimesh.remesh.subdivide: every face into four, a new vertex at each edge's middle (new
    vertices ordered as trimesh's row hash sorts the edges: by second index, then first)."""
    edges = np.sort(faces[:, [0, 1, 1, 2, 2, 0]].reshape((-1, 2)), axis=1)
    keys = (edges[:, 1].astype(np.uint64) << np.uint64(32)) | edges[:, 0].astype(np.uint64)
    _, unique, inverse = np.unique(keys, return_index=True, return_inverse=True)
    mid = vertices[edges[unique]].mean(axis=1)
    mid_idx = inverse.reshape((-1, 3)) + len(vertices)
    new_faces = np.column_stack(
        [
            faces[:, 0], mid_idx[:, 0], mid_idx[:, 2],
            mid_idx[:, 0], faces[:, 1], mid_idx[:, 1],
            mid_idx[:, 2], mid_idx[:, 1], faces[:, 2],
            mid_idx[:, 0], mid_idx[:, 1], mid_idx[:, 2],
        ]
    ).reshape((-1, 3))  # fmt: skip
    return np.vstack((vertices, mid)), new_faces


def _onto_sphere(vertices: np.ndarray, radius: float) -> np.ndarray:
    """Each vertex moved along its direction to the sphere of ``radius`` (trimesh's steps)."""
    scalar = np.sqrt(np.dot(vertices**2, [1, 1, 1]))
    unit = vertices / scalar.reshape((-1, 1))
    vertices += unit * (radius - scalar).reshape((-1, 1))
    return vertices


def icosphere_surface(subdivisions: int, radius: float) -> SurfaceMesh:
    """trimesh's icosphere: the icosahedron subdivided ``subdivisions`` times, the vertices
    pushed onto the sphere of ``radius`` after each. Every vertex is on the convex hull."""
    vertices = np.array(_ICOSAHEDRON_VERTICES, dtype=np.float64)
    faces = np.array(_ICOSAHEDRON_FACES, dtype=np.int64)
    for _ in range(int(subdivisions)):
        vertices, faces = _subdivide(vertices, faces)
        vertices = _onto_sphere(vertices, float(radius))
    if subdivisions <= 0:
        vertices = _onto_sphere(vertices, float(radius))
    return SurfaceMesh(vertices, faces, hull=vertices)

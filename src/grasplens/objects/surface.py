"""An object's surface as two arrays and what a run derives from them, in numpy only.

A simulation run samples hypotheses on the surface (:attr:`SurfaceMesh.triangles`,
:attr:`~SurfaceMesh.area_faces`), places the object by its :attr:`~SurfaceMesh.bounds` and
projects its convex hull (:attr:`~SurfaceMesh.hull_vertices`); none of it needs trimesh, whose
import alone takes longer than a short run. Each array is computed with the operations trimesh
uses, so it has trimesh's bits. :attr:`SurfaceMesh.trimesh` is the same mesh as a
``trimesh.Trimesh`` (trimesh is imported then) for what needs trimesh: stable poses, convex
decompositions, repairs, pictures, proximity queries. Not for loading, repairing or building
meshes (see :mod:`grasplens.objects.loading`, :mod:`grasplens.objects.primitives`).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    import trimesh

__all__ = ["SurfaceMesh", "as_trimesh", "centre_on_bounds", "triangle_areas"]


def _readonly(array: np.ndarray, dtype: type) -> np.ndarray:
    out: np.ndarray = np.array(array, dtype=dtype)
    out.flags.writeable = False
    return out


def triangle_areas(triangles: np.ndarray) -> np.ndarray:
    """Areas of triangles, as ``trimesh.triangles.area`` computes them (the same bits).

    triangles : (m, 3, 3) float, metres. Returns (m,) float, m^2.
    """
    vectors = triangles[:, 1:, :] - triangles[:, :2, :]
    crosses = np.cross(vectors[:, 0], vectors[:, 1])
    return np.sqrt((crosses**2).sum(axis=1)) / 2.0


@dataclass(frozen=True, eq=False)
class SurfaceMesh:
    """A closed triangle mesh, object frame, read-only arrays.

    vertices : (n, 3) float, metres. faces : (m, 3) int64, indices into ``vertices``,
    counter-clockwise seen from outside.
    hull : (h, 3) float, metres: the vertices on the convex hull, in vertex order (what trimesh's
        ``convex_hull.vertices`` holds), when the shape tells them; None: trimesh computes them
        on first use of :attr:`hull_vertices`.
    """

    vertices: np.ndarray
    faces: np.ndarray
    hull: np.ndarray | None = field(default=None, repr=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "vertices", _readonly(self.vertices, np.float64).reshape(-1, 3))
        object.__setattr__(self, "faces", _readonly(self.faces, np.int64).reshape(-1, 3))
        if self.hull is not None:
            object.__setattr__(self, "hull", _readonly(self.hull, np.float64).reshape(-1, 3))

    @classmethod
    def of(cls, mesh: trimesh.Trimesh) -> SurfaceMesh:
        """The surface of a trimesh mesh; :attr:`trimesh` is then that very mesh."""
        surface = cls(np.asarray(mesh.vertices), np.asarray(mesh.faces))
        surface.__dict__["trimesh"] = mesh  # the cached_property below, filled in advance
        return surface

    @functools.cached_property
    def trimesh(self) -> trimesh.Trimesh:
        """This surface as a ``trimesh.Trimesh`` (writable copies of the arrays, not processed):
        made, and trimesh imported, on first use."""
        import trimesh

        return trimesh.Trimesh(vertices=self.vertices.copy(), faces=self.faces.copy(),
                               process=False)  # fmt: skip

    @functools.cached_property
    def triangles(self) -> np.ndarray:
        """(m, 3, 3) float, metres: the corners of each face."""
        return self.vertices[self.faces]

    @functools.cached_property
    def area_faces(self) -> np.ndarray:
        """(m,) float, m^2: the area of each face."""
        return triangle_areas(self.triangles)

    @functools.cached_property
    def bounds(self) -> np.ndarray:
        """(2, 3) float, metres: lowest and highest corner of the vertices that faces use."""
        referenced = np.zeros(len(self.vertices), dtype=bool)
        referenced[self.faces] = True
        used = self.vertices[referenced]
        return np.array([used.min(axis=0), used.max(axis=0)])

    @property
    def extents(self) -> np.ndarray:
        """(3,) float, metres: the size of the axis-aligned bounding box."""
        return np.ptp(self.bounds, axis=0)

    @functools.cached_property
    def hull_vertices(self) -> np.ndarray:
        """(h, 3) float, metres: the vertices on the convex hull, in vertex order: ``hull``, or
        trimesh's ``convex_hull.vertices`` when it was not given."""
        if self.hull is not None:
            return self.hull
        return _readonly(self.trimesh.convex_hull.vertices, np.float64)


def as_trimesh(mesh: SurfaceMesh | trimesh.Trimesh) -> trimesh.Trimesh:
    """``mesh`` as a ``trimesh.Trimesh``: a surface's :attr:`~SurfaceMesh.trimesh`, or ``mesh``
    itself when it is one (for the functions that take either and need trimesh's queries)."""
    return mesh.trimesh if isinstance(mesh, SurfaceMesh) else mesh


def centre_on_bounds(mesh: trimesh.Trimesh) -> np.ndarray:
    """Move ``mesh`` so that its bounding box's centre is at the origin, as every built-in object
    is centred; (3,) float, metres: the shift it was moved by (for its collision parts too)."""
    shift = np.asarray(-mesh.bounds.mean(axis=0), dtype=float)
    mesh.apply_translation(shift)
    return shift

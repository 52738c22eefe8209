"""The object data model: a watertight mesh with its mass properties and collision parts.

An :class:`ObjectModel` is what the simulator, the grasp sampler and the reports receive: the
visual/sampling surface, mass, centre of mass, inertia and the collision geometry
(:class:`CollisionPart`, MuJoCo primitives or convex mesh pieces), all in the object frame.
The surface is held as arrays (:class:`~grasplens.objects.surface.SurfaceMesh`), so a run on a
built-in never imports trimesh; :attr:`ObjectModel.mesh` is the same surface as a trimesh mesh.
This module holds the values; it does not load, repair, decompose or summarise meshes (see
:mod:`grasplens.objects.loading`, :mod:`grasplens.objects.decomposition` and
:mod:`grasplens.objects.library`).
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from grasplens.errors import ConfigError
from grasplens.geometry.se3 import quat_canonical
from grasplens.objects.mass import unit_density_properties
from grasplens.objects.surface import SurfaceMesh

if TYPE_CHECKING:
    import trimesh

__all__ = ["MASS_SOURCES", "PART_KINDS", "CollisionPart", "ObjectModel", "mesh_hash"]

#: Collision part kinds and the length of their ``size`` tuple (MuJoCo's geom convention).
PART_KINDS: dict[str, int] = {"box": 3, "sphere": 1, "cylinder": 2, "capsule": 2, "mesh": 0}
#: Where an object's mass came from, and what each value means.
MASS_SOURCES: dict[str, str] = {
    "file": "read from the object's URDF/MJCF file",
    "user": "given by the user (--mass)",
    "density": "a guess: density x volume (the object's file gives no mass)",
}


def mesh_hash(vertices: np.ndarray, faces: np.ndarray) -> str:
    """Hex sha256 of a mesh's geometry.

    vertices : (n, 3) float, hashed as little-endian float64.
    faces : (m, 3) int, hashed as little-endian int64.
    """
    digest = hashlib.sha256()
    digest.update(np.ascontiguousarray(vertices, dtype="<f8").tobytes())
    digest.update(np.ascontiguousarray(faces, dtype="<i8").tobytes())
    return digest.hexdigest()


def _readonly(array: np.ndarray, dtype: Any) -> np.ndarray:
    out = np.array(array, dtype=dtype)
    out.flags.writeable = False
    return out


@dataclass(frozen=True)
class CollisionPart:
    """One collision geom of an object, in the object frame.

    kind : one of ``PART_KINDS`` ("box", "sphere", "cylinder", "capsule", "mesh").
    size : MuJoCo's size convention, metres: box half-extents (3,), sphere (radius,),
        cylinder/capsule (radius, half-length along the part's z axis); () for "mesh".
    pos : (3,) float, metres, object frame.
    quat : (4,) float, unit quaternion wxyz (w >= 0), object frame.
    vertices : (n, 3) float, metres, in the part frame; only for "mesh" (a convex piece).
    faces : (m, 3) int, indices into ``vertices``; only for "mesh".
    """

    kind: str
    size: tuple[float, ...] = ()
    pos: tuple[float, float, float] = (0.0, 0.0, 0.0)
    quat: tuple[float, float, float, float] = (1.0, 0.0, 0.0, 0.0)
    vertices: np.ndarray | None = field(default=None, compare=False, repr=False)
    faces: np.ndarray | None = field(default=None, compare=False, repr=False)

    def __post_init__(self) -> None:
        if self.kind not in PART_KINDS:
            raise ConfigError(
                f"collision part kind {self.kind!r} is unknown; "
                f"expected one of {sorted(PART_KINDS)}"
            )
        size = tuple(float(s) for s in self.size)
        if len(size) != PART_KINDS[self.kind] or not all(np.isfinite(s) and s > 0 for s in size):
            raise ConfigError(
                f"collision part {self.kind!r} has size {size}; expected "
                f"{PART_KINDS[self.kind]} positive values (MuJoCo's convention)"
            )
        if (self.kind == "mesh") != (self.vertices is not None and self.faces is not None):
            raise ConfigError(
                f"collision part {self.kind!r}: vertices and faces are required for 'mesh' "
                "parts and not allowed for primitives"
            )
        object.__setattr__(self, "size", size)
        object.__setattr__(self, "pos", tuple(float(v) for v in np.reshape(self.pos, 3)))
        quat = quat_canonical(np.reshape(np.asarray(self.quat, dtype=float), 4))
        object.__setattr__(self, "quat", tuple(float(v) for v in quat))
        if self.vertices is not None and self.faces is not None:
            object.__setattr__(self, "vertices", _readonly(self.vertices, float).reshape(-1, 3))
            object.__setattr__(self, "faces", _readonly(self.faces, np.int64).reshape(-1, 3))


@dataclass(frozen=True, eq=False)
class ObjectModel:
    """An object ready to be simulated and sampled.

    name : short identifier (built-in name or file stem).
    surface : watertight, consistently wound mesh; metres, object frame. Used for surface
        sampling, placement and the outline; :attr:`mesh` is the same as a trimesh mesh
        (rendering, stable poses). A ``trimesh.Trimesh`` given here is wrapped
        (:meth:`SurfaceMesh.of <grasplens.objects.surface.SurfaceMesh.of>`), so
        ``ObjectModel(name, mesh, mass, ...)`` works as before the surface was arrays.
    mass : kg.
    com : (3,) float, metres, object frame.
    inertia : (3, 3) float, kg m^2, about ``com``, object-frame axes.
    parts : collision geometry, object frame.
    source : the built-in spec (e.g. ``"box:0.05x0.15x0.2"``), the mesh's absolute path, or
        the absolute path of the URDF/MJCF object file.
    mesh_hash : sha256 of the mesh's vertices and faces (see :func:`mesh_hash`).
    mass_source : one of :data:`MASS_SOURCES`: ``"file"`` (the object file's inertial),
        ``"user"`` (given explicitly) or ``"density"`` (density x volume, a guess).
    mesh_file : absolute path of the mesh file the geometry was read from (``source`` for a
        mesh, the mesh an object file names); None for built-ins.
    """

    name: str
    surface: SurfaceMesh
    mass: float
    com: np.ndarray
    inertia: np.ndarray
    parts: tuple[CollisionPart, ...]
    source: str
    mesh_hash: str
    mass_source: str = "user"
    mesh_file: str | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.surface, SurfaceMesh):  # a trimesh.Trimesh
            object.__setattr__(self, "surface", SurfaceMesh.of(self.surface))
        if self.mass_source not in MASS_SOURCES:
            raise ConfigError(
                f"mass_source {self.mass_source!r} is unknown; expected one of "
                f"{', '.join(MASS_SOURCES)}"
            )
        object.__setattr__(self, "mass", float(self.mass))
        object.__setattr__(self, "com", _readonly(self.com, float).reshape(3))
        object.__setattr__(self, "inertia", _readonly(self.inertia, float).reshape(3, 3))
        object.__setattr__(self, "parts", tuple(self.parts))

    @property
    def mesh(self) -> trimesh.Trimesh:
        """The surface as a ``trimesh.Trimesh`` (made, and trimesh imported, on first use)."""
        return self.surface.trimesh

    @property
    def extents(self) -> np.ndarray:
        """(3,) float, metres: axis-aligned bounding-box size in the object frame."""
        return np.asarray(self.surface.extents, dtype=float)

    @property
    def volume(self) -> float:
        """Enclosed volume of the mesh, m^3."""
        return unit_density_properties(self.surface.triangles)[0]

    def __repr__(self) -> str:
        ext = "x".join(f"{e:.3f}" for e in self.extents)
        return (
            f"ObjectModel(name={self.name!r}, extents_m={ext}, mass_kg={self.mass:.4g} "
            f"({self.mass_source}), "
            f"parts={len(self.parts)}, source={self.source!r})"
        )

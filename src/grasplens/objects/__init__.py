"""Objects to grasp: load, repair and validate meshes, mass properties, collision geometry.

:func:`load_object` turns a spec — a built-in name (``"mug"``), a built-in with sizes
(``"box:0.05x0.15x0.2"``) or a mesh file (OBJ/STL/PLY/GLB) — into an :class:`ObjectModel`:
watertight mesh, mass, centre of mass, inertia and collision parts (MuJoCo primitives for
built-ins, a cached convex decomposition for meshes). Stable resting poses come from
:func:`stable_poses`. This package only re-exports; each concept has its own module (``library``
joins them into :func:`load_object`). Not for building MuJoCo scenes (see ``grasplens.sim``).
"""

from __future__ import annotations

from grasplens.objects.builtin import BUILTIN_DESCRIPTIONS, BUILTIN_OBJECTS, PLANAR_OBJECTS
from grasplens.objects.decomposition import DECOMPOSITION_METHODS, convex_decomposition
from grasplens.objects.library import GENERIC_MESH_STEMS, describe, load_object, object_name
from grasplens.objects.loading import MAX_FACES, SUPPORTED_EXTENSIONS, check_max_faces, load_mesh
from grasplens.objects.mass import DEFAULT_DENSITY, MassProperties, mass_properties
from grasplens.objects.model import CollisionPart, ObjectModel, mesh_hash
from grasplens.objects.stable_poses import StablePose, stable_poses

__all__ = [
    "BUILTIN_DESCRIPTIONS",
    "BUILTIN_OBJECTS",
    "DECOMPOSITION_METHODS",
    "DEFAULT_DENSITY",
    "GENERIC_MESH_STEMS",
    "MAX_FACES",
    "SUPPORTED_EXTENSIONS",
    "CollisionPart",
    "MassProperties",
    "PLANAR_OBJECTS",
    "ObjectModel",
    "StablePose",
    "check_max_faces",
    "convex_decomposition",
    "describe",
    "load_mesh",
    "load_object",
    "mass_properties",
    "mesh_hash",
    "object_name",
    "stable_poses",
]

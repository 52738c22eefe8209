"""Objects to grasp: load, repair and validate meshes, mass properties, collision geometry.

:func:`load_object` turns a spec — a built-in name (``"mug"``), a built-in with sizes
(``"box:0.05x0.15x0.2"``), a mesh file (OBJ/STL/PLY/GLB) or an object file (URDF/MJCF of one
rigid object, :func:`read_description`) — into an :class:`ObjectModel`: watertight mesh, mass
(and where it came from: ``mass_source``), centre of mass, inertia and collision parts (MuJoCo
primitives for built-ins, a cached convex decomposition for meshes). Stable resting poses come from
:func:`stable_poses`. This package only re-exports; each concept has its own module (``library``
joins them into :func:`load_object`). Not for building MuJoCo scenes (see ``grasplens.sim``).
"""

from __future__ import annotations

from grasplens.objects.builtin import BUILTIN_DESCRIPTIONS, BUILTIN_OBJECTS, PLANAR_OBJECTS
from grasplens.objects.decomposition import DECOMPOSITION_METHODS, convex_decomposition
from grasplens.objects.description import (
    DESCRIPTION_EXTENSIONS,
    ObjectDescription,
    is_description_file,
    read_description,
)
from grasplens.objects.library import (
    GENERIC_DECLARED_NAMES,
    GENERIC_MESH_STEMS,
    describe,
    described_name,
    load_object,
    object_name,
)
from grasplens.objects.loading import MAX_FACES, SUPPORTED_EXTENSIONS, check_max_faces, load_mesh
from grasplens.objects.mass import DEFAULT_DENSITY, MassProperties, mass_properties
from grasplens.objects.model import MASS_SOURCES, CollisionPart, ObjectModel, mesh_hash
from grasplens.objects.stable_poses import StablePose, stable_poses

__all__ = [
    "BUILTIN_DESCRIPTIONS",
    "BUILTIN_OBJECTS",
    "DECOMPOSITION_METHODS",
    "DEFAULT_DENSITY",
    "DESCRIPTION_EXTENSIONS",
    "GENERIC_DECLARED_NAMES",
    "GENERIC_MESH_STEMS",
    "MASS_SOURCES",
    "MAX_FACES",
    "SUPPORTED_EXTENSIONS",
    "CollisionPart",
    "MassProperties",
    "PLANAR_OBJECTS",
    "ObjectDescription",
    "ObjectModel",
    "StablePose",
    "check_max_faces",
    "convex_decomposition",
    "describe",
    "described_name",
    "is_description_file",
    "load_mesh",
    "load_object",
    "mass_properties",
    "mesh_hash",
    "object_name",
    "read_description",
    "stable_poses",
]

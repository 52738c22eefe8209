"""Objects to grasp: load, repair and validate meshes, mass properties, collision geometry.

:func:`load_object` turns a spec — a built-in name (``"mug"``), a built-in with sizes
(``"box:0.05x0.15x0.2"``), a mesh file (OBJ/STL/PLY/GLB) or an object file (URDF/MJCF of one
rigid object, :func:`read_description`) — into an :class:`ObjectModel`: watertight surface
(:class:`SurfaceMesh`, numpy arrays; ``ObjectModel.mesh`` is it as a trimesh mesh), mass
(and where it came from: ``mass_source``), centre of mass, inertia and collision parts (MuJoCo
primitives for built-ins, a cached convex decomposition for meshes). Stable resting poses come from
:func:`stable_poses`. This package only re-exports; each concept has its own module (``library``
joins them into :func:`load_object`). Not for building MuJoCo scenes (see ``grasplens.sim``).

Every name is imported from its module on first use (``_EXPORTS``; see
:mod:`grasplens`), so importing the package loads none of them.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

# Also the name of a submodule: bound now, since importing that submodule (which the package's
# own modules do) would set the attribute to the module instead.
from grasplens.objects.stable_poses import stable_poses

if TYPE_CHECKING:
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
    from grasplens.objects.loading import (
        MAX_FACES,
        SUPPORTED_EXTENSIONS,
        check_max_faces,
        load_mesh,
    )
    from grasplens.objects.mass import DEFAULT_DENSITY, MassProperties, mass_properties
    from grasplens.objects.model import MASS_SOURCES, CollisionPart, ObjectModel, mesh_hash
    from grasplens.objects.stable_poses import StablePose
    from grasplens.objects.surface import SurfaceMesh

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
    "SurfaceMesh",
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

#: Where each lazily imported name of ``__all__`` is defined.
_EXPORTS: dict[str, str] = {
    "BUILTIN_DESCRIPTIONS": "grasplens.objects.builtin",
    "BUILTIN_OBJECTS": "grasplens.objects.builtin",
    "DECOMPOSITION_METHODS": "grasplens.objects.decomposition",
    "DEFAULT_DENSITY": "grasplens.objects.mass",
    "DESCRIPTION_EXTENSIONS": "grasplens.objects.description",
    "GENERIC_DECLARED_NAMES": "grasplens.objects.library",
    "GENERIC_MESH_STEMS": "grasplens.objects.library",
    "MASS_SOURCES": "grasplens.objects.model",
    "MAX_FACES": "grasplens.objects.loading",
    "SUPPORTED_EXTENSIONS": "grasplens.objects.loading",
    "CollisionPart": "grasplens.objects.model",
    "MassProperties": "grasplens.objects.mass",
    "PLANAR_OBJECTS": "grasplens.objects.builtin",
    "ObjectDescription": "grasplens.objects.description",
    "ObjectModel": "grasplens.objects.model",
    "StablePose": "grasplens.objects.stable_poses",
    "SurfaceMesh": "grasplens.objects.surface",
    "check_max_faces": "grasplens.objects.loading",
    "convex_decomposition": "grasplens.objects.decomposition",
    "describe": "grasplens.objects.library",
    "described_name": "grasplens.objects.library",
    "is_description_file": "grasplens.objects.description",
    "load_mesh": "grasplens.objects.loading",
    "load_object": "grasplens.objects.library",
    "mass_properties": "grasplens.objects.mass",
    "mesh_hash": "grasplens.objects.model",
    "object_name": "grasplens.objects.library",
    "read_description": "grasplens.objects.description",
}

if not TYPE_CHECKING:  # type checkers see the imports above, not a catch-all __getattr__

    def __getattr__(name: str) -> object:
        from grasplens import _lazy_attribute

        return _lazy_attribute(__name__, _EXPORTS, name)

    def __dir__() -> list[str]:
        return sorted({*globals(), *__all__})

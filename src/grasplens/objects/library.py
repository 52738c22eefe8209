"""The object library: an :class:`ObjectModel` from a spec, and its summary.

:func:`load_object` turns a spec — a built-in name (``"mug"``), a built-in with sizes
(``"box:0.05x0.15x0.2"``) or a mesh file (OBJ/STL/PLY/GLB) — into an
:class:`~grasplens.objects.model.ObjectModel`, joining the modules that each do one step
(built-in geometry, mesh loading and repair, mass properties, convex decomposition);
:func:`describe` summarises one for ``grasplens objects show``. Import both from
:mod:`grasplens.objects`. Not for the steps themselves (see :mod:`grasplens.objects.builtin`,
:mod:`grasplens.objects.loading`, :mod:`grasplens.objects.mass`,
:mod:`grasplens.objects.decomposition`).
"""

from __future__ import annotations

from os import PathLike
from pathlib import Path
from typing import Any

from grasplens.errors import ConfigError
from grasplens.objects.builtin import BUILTIN_OBJECTS, builtin_geometry, is_builtin_spec
from grasplens.objects.decomposition import DECOMPOSITION_METHODS, convex_decomposition
from grasplens.objects.loading import MAX_FACES, SUPPORTED_EXTENSIONS, check_max_faces, load_mesh
from grasplens.objects.mass import DEFAULT_DENSITY, mass_properties
from grasplens.objects.model import CollisionPart, ObjectModel, mesh_hash
from grasplens.objects.stable_poses import stable_poses

__all__ = ["GENERIC_MESH_STEMS", "describe", "load_object", "object_name"]

#: File stems that say nothing about the object (dataset conventions such as YCB's
#: ``<Object>/textured_simple_reoriented.obj``): the parent folder names the object instead.
GENERIC_MESH_STEMS: frozenset[str] = frozenset(
    {
        "textured_simple_reoriented",
        "textured_simple",
        "textured",
        "model",
        "model_normalized",
        "mesh",
        "nontextured",
        "google_16k",
        "visual",
        "collision",
    }
)


def object_name(path: str | PathLike[str]) -> str:
    """Name of an object loaded from ``path``: the file stem, or the folder name when the stem
    is generic (``YcbTomatoSoupCan/textured_simple_reoriented.obj`` → ``"YcbTomatoSoupCan"``)."""
    file = Path(path)
    if file.stem.lower() in GENERIC_MESH_STEMS and file.resolve().parent.name:
        return file.resolve().parent.name
    return file.stem


def load_object(
    spec: str | PathLike[str],
    *,
    mass: float | None = None,
    density: float = DEFAULT_DENSITY,
    decomposition: str = "coacd",
    cache_dir: str | PathLike[str] | None = None,
    max_faces: int = MAX_FACES,
) -> ObjectModel:
    """Build an :class:`ObjectModel` from a built-in spec or a mesh file.

    Parameters
    ----------
    spec : ``"box"``, ``"cylinder"``, ``"sphere"``, ``"mug"``, a built-in with sizes in metres
        (``"box:0.12x0.12x0.12"`` full extents, ``"cylinder:0.03x0.10"`` radius x height,
        ``"sphere:0.035"`` radius), or the path of an OBJ/STL/PLY/GLB file in metres.
    mass : kg; default ``density`` x volume.
    density : kg/m^3, used when ``mass`` is None.
    decomposition : ``"coacd"``, ``"vhacd"`` or ``"hull"``; for meshes only (built-ins collide
        through MuJoCo primitives).
    cache_dir : convex decomposition cache folder (see
        :func:`~grasplens.objects.cache.cache_directory`).
    max_faces : most faces a mesh file may have (as stored, before repair), checked right after
        reading and before repair, decomposition or stable poses; built-ins are not limited
        (their meshes are small and fixed).

    Returns
    -------
    The object in its own frame: the file's frame for meshes (not re-centred); for built-ins
    the bounding-box centre is the origin.

    Raises
    ------
    ConfigError
        Unknown name that is not a mesh path, bad built-in size syntax, bad mass or density,
        unknown decomposition method, ``max_faces`` not a positive integer.
    MeshError
        The mesh file cannot be loaded, repaired or decomposed, or has more than ``max_faces``
        faces.
    """
    max_faces = check_max_faces(max_faces)
    if decomposition not in DECOMPOSITION_METHODS:
        raise ConfigError(
            f"decomposition {decomposition!r} is unknown; expected one of {DECOMPOSITION_METHODS}"
        )
    text = str(spec)
    if not isinstance(spec, PathLike) and is_builtin_spec(text):
        geometry = builtin_geometry(text)
        props = mass_properties(geometry.mesh, mass=mass, density=density)
        return ObjectModel(
            name=geometry.name,
            mesh=geometry.mesh,
            mass=props.mass,
            com=props.com,
            inertia=props.inertia,
            parts=geometry.parts,
            source=geometry.spec,
            mesh_hash=mesh_hash(geometry.mesh.vertices, geometry.mesh.faces),
        )

    path = Path(text).expanduser()
    if path.suffix.lower() not in SUPPORTED_EXTENSIONS and not path.is_file():
        raise ConfigError(
            f"object {text!r} is neither a built-in ({', '.join(BUILTIN_OBJECTS)}, optionally "
            "with sizes such as 'box:0.05x0.15x0.2') nor an existing mesh file "
            f"({', '.join(SUPPORTED_EXTENSIONS)})"
        )
    mesh = load_mesh(path, max_faces=max_faces)
    props = mass_properties(mesh, mass=mass, density=density)
    name = object_name(path)
    pieces = convex_decomposition(
        mesh, method=decomposition, cache_dir=cache_dir, name=mesh.metadata["file_path"]
    )
    parts = tuple(CollisionPart("mesh", vertices=v, faces=f) for v, f in pieces)
    return ObjectModel(
        name=name,
        mesh=mesh,
        mass=props.mass,
        com=props.com,
        inertia=props.inertia,
        parts=parts,
        source=mesh.metadata["file_path"],
        mesh_hash=mesh_hash(mesh.vertices, mesh.faces),
    )


def describe(obj: ObjectModel, *, max_poses: int = 8) -> dict[str, Any]:
    """A JSON-friendly summary of an object (for ``grasplens objects show``).

    Every number is a plain ``float``/``int``; lengths in metres, mass in kg, poses as
    ``T_world_obj`` resting on the plane z = 0 (position metres, quaternion wxyz).
    """
    kinds: dict[str, int] = {}
    for part in obj.parts:
        kinds[part.kind] = kinds.get(part.kind, 0) + 1
    return {
        "name": obj.name,
        "source": obj.source,
        "mass_kg": float(obj.mass),
        "volume_m3": float(obj.volume),
        "extents_m": [float(v) for v in obj.extents],
        "com_m": [float(v) for v in obj.com],
        "inertia_kg_m2": [[float(v) for v in row] for row in obj.inertia],
        "n_faces": int(len(obj.mesh.faces)),
        "n_collision_parts": len(obj.parts),
        "n_convex_parts": kinds.get("mesh", 0),
        "collision_part_kinds": kinds,
        "mesh_hash": obj.mesh_hash,
        "stable_poses": [
            {
                "index": pose.index,
                "probability": float(pose.probability),
                "pos_m": [float(v) for v in pose.transform.pos],
                "quat_wxyz": [float(v) for v in pose.transform.quat],
            }
            for pose in stable_poses(obj, max_poses=max_poses)
        ],
    }

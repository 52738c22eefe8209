"""The object library: an :class:`ObjectModel` from a spec, and its summary.

:func:`load_object` turns a spec — a built-in name (``"mug"``), a built-in with sizes
(``"box:0.05x0.15x0.2"``), a mesh file (OBJ/STL/PLY/GLB) or an object file (URDF/MJCF) — into
an :class:`~grasplens.objects.model.ObjectModel`, joining the modules that each do one step
(built-in geometry, object files, mesh loading and repair, mass properties, convex
decomposition), and warns (:class:`~grasplens.errors.MassGuessWarning`) when the mass of an
object read from a file is a density guess;
:func:`describe` summarises one for ``grasplens objects show``. Import both from
:mod:`grasplens.objects`. Not for the steps themselves (see :mod:`grasplens.objects.builtin`,
:mod:`grasplens.objects.loading`, :mod:`grasplens.objects.mass`,
:mod:`grasplens.objects.decomposition`).
"""

from __future__ import annotations

import warnings
from collections.abc import Iterator
from contextlib import contextmanager
from os import PathLike
from pathlib import Path
from typing import TYPE_CHECKING, Any

from grasplens.errors import ConfigError, MassGuessWarning, MeshError
from grasplens.objects.builtin import (
    BUILTIN_OBJECTS,
    PLANAR_OBJECTS,
    BuiltinGeometry,
    builtin_geometry,
    is_builtin_spec,
)
from grasplens.objects.decomposition import DECOMPOSITION_METHODS, convex_decomposition
from grasplens.objects.description import (
    DESCRIPTION_EXTENSIONS,
    ObjectDescription,
    description_mass,
    is_description_file,
    read_description,
)
from grasplens.objects.loading import MAX_FACES, SUPPORTED_EXTENSIONS, check_max_faces, load_mesh
from grasplens.objects.mass import DEFAULT_DENSITY, MassProperties, mass_properties
from grasplens.objects.model import CollisionPart, ObjectModel, mesh_hash
from grasplens.objects.stable_poses import stable_poses
from grasplens.objects.surface import SurfaceMesh

if TYPE_CHECKING:
    import trimesh

__all__ = [
    "GENERIC_DECLARED_NAMES",
    "GENERIC_MESH_STEMS",
    "builtin_model",
    "describe",
    "described_name",
    "load_object",
    "object_name",
]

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
#: Names an object file may declare that say nothing about the object (YCB's URDFs are all
#: ``<robot name="model.urdf">``): the file's own name decides instead (see :func:`object_name`).
GENERIC_DECLARED_NAMES: frozenset[str] = frozenset(
    {"robot", "object", "body", "untitled", "unnamed", "urdf", "mujoco", "mjcf", "scene"}
)


def object_name(path: str | PathLike[str]) -> str:
    """Name of an object loaded from ``path``: the file stem, or the folder name when the stem
    is generic (``YcbTomatoSoupCan/textured_simple_reoriented.obj`` → ``"YcbTomatoSoupCan"``)."""
    file = Path(path)
    if file.stem.lower() in GENERIC_MESH_STEMS and file.resolve().parent.name:
        return file.resolve().parent.name
    return file.stem


def described_name(description: ObjectDescription) -> str:
    """Name of an object read from an object file: the name the file declares (URDF robot
    name, MJCF model name) unless it is missing or generic, else :func:`object_name` of the
    file (``YcbCrackerBox/model.urdf`` declaring ``"model.urdf"`` → ``"YcbCrackerBox"``)."""
    declared = (description.declared_name or "").strip()
    generic = GENERIC_MESH_STEMS | GENERIC_DECLARED_NAMES
    if declared and not {declared.lower(), Path(declared).stem.lower()} & generic:
        return declared
    return object_name(description.path)


def builtin_model(
    geometry: BuiltinGeometry, *, mass: float | None = None, density: float = DEFAULT_DENSITY
) -> ObjectModel:
    """The :class:`ObjectModel` of a built-in's geometry (surface and primitive collision parts,
    object frame): mass ``mass`` kg, else density x volume; inertia and centre of mass from
    the surface."""
    surface = geometry.surface
    props = mass_properties(surface, mass=mass, density=density)
    return ObjectModel(
        name=geometry.name,
        surface=surface,
        mass=props.mass,
        com=props.com,
        inertia=props.inertia,
        parts=geometry.parts,
        source=geometry.spec,
        mesh_hash=mesh_hash(surface.vertices, surface.faces),
        mass_source="density" if mass is None else "user",
    )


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
        ``"sphere:0.035"`` radius), the path of an OBJ/STL/PLY/GLB file in metres, or the path
        of a URDF (``.urdf``) or MJCF (``.xml``) file of one rigid object (see
        :mod:`grasplens.objects.description`): its visual (else collision) mesh is the
        geometry and its inertial the mass, centre of mass and inertia.
    mass : kg; wins over the file's mass (an object file's centre of mass is kept, its inertia
        scaled). Default: the object file's mass, else ``density`` x volume.
    density : kg/m^3, used when neither ``mass`` nor the file gives a mass; the guess is then
        announced by a :class:`~grasplens.errors.MassGuessWarning` for objects read from files
        (built-ins are defined by their density).
    decomposition : ``"coacd"``, ``"vhacd"`` or ``"hull"``; for meshes only (built-ins collide
        through MuJoCo primitives).
    cache_dir : convex decomposition cache folder (see
        :func:`~grasplens.objects.cache.cache_directory`).
    max_faces : most faces a mesh file may have (as stored, before repair), checked right after
        reading and before repair, decomposition or stable poses; built-ins are not limited
        (their meshes are small and fixed).

    Returns
    -------
    The object in its own frame: the file's frame for meshes (not re-centred), the link's or
    body's frame for object files; for built-ins the bounding-box centre is the origin.
    ``mass_source`` says where the mass came from (``"file"``, ``"user"``, ``"density"``).

    Raises
    ------
    ConfigError
        Unknown name that is not a mesh path, bad built-in size syntax, bad mass or density,
        unknown decomposition method, ``max_faces`` not a positive integer.
    MeshError
        The mesh file cannot be loaded, repaired or decomposed, or has more than ``max_faces``
        faces; an object file is invalid (naming the file and the element).
    """
    max_faces = check_max_faces(max_faces)
    if decomposition not in DECOMPOSITION_METHODS:
        raise ConfigError(
            f"decomposition {decomposition!r} is unknown; expected one of {DECOMPOSITION_METHODS}"
        )
    text = str(spec)
    if not isinstance(spec, PathLike) and is_builtin_spec(text):
        geometry = builtin_geometry(text)
        with _mass_of(text):
            return builtin_model(geometry, mass=mass, density=density)

    path = Path(text).expanduser()
    if path.is_dir():
        raise MeshError(_directory_message(text, path))
    if is_description_file(path):
        description = read_description(path)
        mesh = _described_mesh(description, max_faces)
        with _mass_of(text):
            props, source = description_mass(description, mesh, mass=mass, density=density)
        name, origin = described_name(description), str(description.path)
    elif path.suffix.lower() not in SUPPORTED_EXTENSIONS and not path.is_file():
        raise ConfigError(
            f"object {text!r} is neither a built-in ({', '.join(BUILTIN_OBJECTS)}, optionally "
            "with sizes such as 'box:0.05x0.15x0.2'; the flat shapes "
            f"{', '.join(PLANAR_OBJECTS)}) nor an existing mesh file "
            f"({', '.join(SUPPORTED_EXTENSIONS)}) or object file "
            f"({', '.join(DESCRIPTION_EXTENSIONS)})"
        )
    else:
        mesh = load_mesh(path, max_faces=max_faces)
        with _mass_of(text):
            props = mass_properties(mesh, mass=mass, density=density)
        source = "density" if mass is None else "user"
        name, origin = object_name(path), mesh.metadata["file_path"]
    pieces = convex_decomposition(
        mesh, method=decomposition, cache_dir=cache_dir, name=mesh.metadata["file_path"]
    )
    parts = tuple(CollisionPart("mesh", vertices=v, faces=f) for v, f in pieces)
    obj = ObjectModel(
        name=name,
        surface=SurfaceMesh.of(mesh),
        mass=props.mass,
        com=props.com,
        inertia=props.inertia,
        parts=parts,
        source=origin,
        mesh_hash=mesh_hash(mesh.vertices, mesh.faces),
        mass_source=source,
        mesh_file=mesh.metadata["file_path"],
    )
    if source == "density":
        warnings.warn(_guess_warning(obj, props, density), stacklevel=2)
    return obj


@contextmanager
def _mass_of(text: str) -> Iterator[None]:
    """Name the object in a refused mass or density (the value alone does not say whose)."""
    try:
        yield
    except ConfigError as exc:
        raise ConfigError(f"object {text!r}: {exc}") from exc


def _directory_message(text: str, path: Path) -> str:
    """Why a folder is not an object, with the object and mesh files it holds (a few)."""
    inside = sorted(
        p.name
        for p in path.iterdir()
        if p.suffix.lower() in SUPPORTED_EXTENSIONS + DESCRIPTION_EXTENSIONS and p.is_file()
    )
    hint = f"; it holds {', '.join(inside[:5])}" + (", ..." if len(inside) > 5 else "")
    return (
        f"object {text!r} is a directory, not a file; expected a mesh file "
        f"({', '.join(SUPPORTED_EXTENSIONS)}) or object file ({', '.join(DESCRIPTION_EXTENSIONS)})"
        + (hint if inside else "")
    )


def _described_mesh(description: ObjectDescription, max_faces: int) -> trimesh.Trimesh:
    """The mesh an object file names, in the object frame; errors name the object file too."""
    try:
        return load_mesh(description.mesh_path, max_faces=max_faces,
                         transform=description.transform)  # fmt: skip
    except MeshError as exc:
        raise MeshError(
            f"{str(description.path)!r}: {description.mesh_element} names a mesh that cannot be "
            f"used: {exc}"
        ) from exc


def _guess_warning(obj: ObjectModel, props: MassProperties, density: float) -> MassGuessWarning:
    return MassGuessWarning(
        f"object {obj.name!r} has no mass in its file; using density {density:g} kg/m^3 x "
        f"volume = {props.mass:.4g} kg; pass --mass KG"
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
        "mesh_file": obj.mesh_file,
        "mass_kg": float(obj.mass),
        "mass_source": obj.mass_source,
        "volume_m3": float(obj.volume),
        "extents_m": [float(v) for v in obj.extents],
        "com_m": [float(v) for v in obj.com],
        "inertia_kg_m2": [[float(v) for v in row] for row in obj.inertia],
        "n_faces": int(len(obj.surface.faces)),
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

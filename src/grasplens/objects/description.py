"""Object files: a URDF or MJCF file that describes one rigid object, read without running it.

:func:`read_description` parses a URDF (``<robot>`` with one ``<link>``) or an MJCF file of a
single free object (``<mujoco>`` whose ``<worldbody>`` holds one ``<body>`` with a free joint or
none) with :mod:`xml.etree`: nothing in the file is executed, no DTD or entity is accepted and no
other file is included. It returns an :class:`ObjectDescription`: the mesh file that is the
object's geometry (the visual mesh, else the collision mesh; a path relative to the file, for
MJCF through the compiler's ``meshdir``/``assetdir``), where that mesh sits in the object frame
(the element's origin and the mesh scale), the name the file declares, and the mass the file
states (URDF ``<inertial>``; MJCF ``<inertial>``, or the mesh geom's ``mass`` or ``density``).
:func:`description_mass` turns that into mass, centre of mass and inertia, and says where the
mass came from (:data:`~grasplens.objects.model.MASS_SOURCES`). The object frame is the link's
(URDF) or the body's (MJCF) frame. Every refusal is a one-line
:class:`~grasplens.errors.MeshError` naming the file, the element and what was expected. Not for
loading the mesh itself (see :mod:`grasplens.objects.loading`) nor for gripper models (see
:mod:`grasplens.grippers.mjcf`).

This module is the entry point; the work is split by concern: :mod:`~grasplens.objects.xml_reader`
(the file checks and shared parsing), :mod:`~grasplens.objects.urdf_reader`,
:mod:`~grasplens.objects.mjcf_reader` and :mod:`~grasplens.objects.mjcf_settings` (compiler,
default classes, orientations), :mod:`~grasplens.objects.description_types` (the values).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from grasplens.errors import MeshError
from grasplens.objects.description_types import FileInertial, ObjectDescription
from grasplens.objects.mass import DEFAULT_DENSITY, MassProperties, mass_properties
from grasplens.objects.mjcf_reader import read_mjcf
from grasplens.objects.urdf_reader import read_urdf
from grasplens.objects.xml_reader import MAX_DESCRIPTION_BYTES, XmlReader

if TYPE_CHECKING:
    import trimesh

__all__ = [
    "DESCRIPTION_EXTENSIONS",
    "MAX_DESCRIPTION_BYTES",
    "FileInertial",
    "ObjectDescription",
    "description_mass",
    "is_description_file",
    "read_description",
]

#: File extensions read as object files (URDF or MJCF; the root element decides which).
DESCRIPTION_EXTENSIONS: tuple[str, ...] = (".urdf", ".xml")


def is_description_file(path: str | os.PathLike[str]) -> bool:
    """Whether ``path`` names an object file by its extension (``.urdf``, ``.xml``)."""
    return Path(path).suffix.lower() in DESCRIPTION_EXTENSIONS


def read_description(path: str | os.PathLike[str]) -> ObjectDescription:
    """Read a URDF or MJCF object file (see the module docstring for what is accepted).

    Raises
    ------
    MeshError
        The file is missing, too large, not well-formed XML, declares a DTD or entities, is
        neither URDF nor MJCF, describes more than one rigid body, names no mesh or a mesh that
        does not exist, or states an invalid mass, origin, scale or inertia; the message names
        the file and the element.
    """
    file = Path(path).expanduser().resolve()
    reader = XmlReader(file)
    root = reader.parse()
    if root.tag == "robot":
        return read_urdf(reader, root)
    if root.tag == "mujoco":
        return read_mjcf(reader, root)
    raise reader.error(
        f"root element is <{root.tag}>; expected <robot> (URDF) or <mujoco> (MJCF) describing "
        "one object"
    )


def description_mass(
    description: ObjectDescription,
    mesh: trimesh.Trimesh,
    *,
    mass: float | None = None,
    density: float = DEFAULT_DENSITY,
) -> tuple[MassProperties, str]:
    """Mass properties of a described object, and where its mass came from.

    mesh : the object's closed mesh, metres, object frame.
    mass : kg; given, it wins (``"user"``): the file's centre of mass is kept and its inertia
        scaled to ``mass``; without a file inertial the mesh's are used.
    density : kg/m^3, for a guess when neither ``mass`` nor the file gives a mass
        (``"density"``).

    Returns ``(properties, mass_source)``, ``mass_source`` one of ``"file"``, ``"user"``,
    ``"density"``.

    Raises
    ------
    ConfigError
        ``mass`` or ``density`` is not a finite positive number.
    """
    inertial = description.inertial
    if inertial is not None:
        _check_com_inside(description, inertial, mesh)
    if mass is not None:
        props = mass_properties(mesh, mass=mass)
        if inertial is not None:
            inertia = inertial.inertia * (props.mass / inertial.mass)
            props = MassProperties(props.mass, props.volume, inertial.com, inertia)
        return props, "user"
    if inertial is not None:
        volume = mass_properties(mesh, mass=inertial.mass).volume
        return MassProperties(inertial.mass, volume, inertial.com, inertial.inertia), "file"
    if description.geom_mass is not None:
        return mass_properties(mesh, mass=description.geom_mass), "file"
    if description.geom_density is not None:
        return mass_properties(mesh, density=description.geom_density), "file"
    return mass_properties(mesh, density=density), "density"


def _check_com_inside(
    description: ObjectDescription, inertial: FileInertial, mesh: trimesh.Trimesh
) -> None:
    """A rigid body's centre of mass lies inside the convex hull of its mass: refuse one
    outside (wrong units or frame; it would also leave the object no stable pose)."""
    hull = mesh.convex_hull
    # Signed distances to the hull's face planes; all <= 0 (within 1 micrometre) is inside.
    normals = np.asarray(hull.face_normals, dtype=float)
    offsets = np.einsum("ij,ij->i", normals, hull.triangles[:, 0, :])
    outside = float(np.max(normals @ inertial.com - offsets))
    if outside > 1e-6:
        point = ", ".join(f"{v:.4g}" for v in inertial.com)
        low, high = (", ".join(f"{v:.4g}" for v in b) for b in mesh.bounds)
        raise MeshError(
            f"{str(description.path)!r}: {inertial.element} puts the centre of mass at "
            f"({point}) m, {outside * 1000:.3g} mm outside the convex hull of the mesh "
            f"(bounds ({low}) to ({high}) m); expected a point inside the object (check the "
            "origin's units and frame)"
        )

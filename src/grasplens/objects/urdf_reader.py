"""URDF object files: one ``<robot>`` with one ``<link>``, read into an ObjectDescription.

:func:`read_urdf` takes the link's one visual mesh (else its one collision mesh), placed by the
element's ``<origin xyz rpy>`` and the mesh ``scale``, and the link's ``<inertial>`` (mass, origin,
inertia). Refusals name the file and the element. Not for checking the file itself (see
:mod:`~grasplens.objects.xml_reader`), MJCF files (:mod:`~grasplens.objects.mjcf_reader`) or
robot URDFs with joints.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from grasplens.objects.description_types import FileInertial, ObjectDescription
from grasplens.objects.xml_reader import XmlReader, mesh_scale, mesh_transform, named

__all__ = ["read_urdf"]


def read_urdf(reader: XmlReader, root: ET.Element) -> ObjectDescription:
    """The object a URDF file describes (``root``: its parsed ``<robot>``, see the module
    docstring); a MeshError naming the file and element otherwise."""
    links = root.findall("link")
    if len(links) != 1:
        names = ", ".join(named(link) for link in links) or "none"
        raise reader.error(
            f"<robot> has {len(links)} <link> elements ({names}); expected one link: a single "
            "rigid object"
        )
    link = links[0]
    where = f"link {named(link)}"
    mesh_path, mesh_element, transform = _urdf_mesh(reader, link, where)
    inertials = link.findall("inertial")
    if len(inertials) > 1:
        raise reader.error(f"{where} has {len(inertials)} <inertial> elements; expected one")
    inertial = _urdf_inertial(reader, inertials[0], where) if inertials else None
    return ObjectDescription(
        path=reader.file,
        format="urdf",
        declared_name=root.get("name"),
        mesh_path=mesh_path,
        mesh_element=mesh_element,
        transform=transform,
        inertial=inertial,
    )


def _urdf_origin(
    reader: XmlReader, origin: ET.Element | None, where: str
) -> tuple[np.ndarray, ...]:
    """(rotation (3, 3), position (3,) metres) of a URDF ``<origin xyz rpy>`` (rpy: radians,
    fixed axes x, y, z)."""
    from scipy.spatial.transform import Rotation  # on use: scipy.spatial takes a while to load

    if origin is None:
        return np.eye(3), np.zeros(3)
    xyz = reader.numbers(origin.get("xyz"), 3, f"{where} <origin xyz>", "metres",
                         default=(0.0, 0.0, 0.0))  # fmt: skip
    rpy = reader.numbers(origin.get("rpy"), 3, f"{where} <origin rpy>", "radians",
                         default=(0.0, 0.0, 0.0))  # fmt: skip
    return Rotation.from_euler("xyz", rpy).as_matrix(), xyz


def _urdf_mesh(reader: XmlReader, link: ET.Element, where: str) -> tuple[Path, str, np.ndarray]:
    """The link's mesh: its one visual mesh, else its one collision mesh."""
    primitives: list[str] = []
    for kind in ("visual", "collision"):
        meshes = []
        for elem in link.findall(kind):
            geometry = elem.find("geometry")
            shapes = [] if geometry is None else [c for c in geometry if isinstance(c.tag, str)]
            if len(shapes) != 1:
                raise reader.error(
                    f"{where} <{kind}> has {len(shapes)} shapes in <geometry>; expected one "
                    "(e.g. <mesh filename=...>)"
                )
            if shapes[0].tag == "mesh":
                meshes.append((elem, shapes[0]))
            else:
                primitives.append(f"<{shapes[0].tag}>")
        if len(meshes) > 1:
            files = ", ".join(repr(m.get("filename")) for _, m in meshes)
            raise reader.error(
                f"{where} has {len(meshes)} <{kind}> meshes ({files}); expected one (grasplens "
                "simulates one rigid mesh per object: merge them into one file)"
            )
        if meshes:
            elem, mesh = meshes[0]
            element = f"{where} <{kind}>"
            path = reader.mesh_file(mesh.get("filename"), reader.folder, f"{element} <mesh>")
            scale = mesh_scale(reader, mesh.get("scale"), f"{element} <mesh scale>")
            rotation, position = _urdf_origin(reader, elem.find("origin"), element)
            return path, element, mesh_transform(rotation, position, scale)
    if primitives:
        raise reader.error(
            f"{where} has only primitive geometry ({', '.join(primitives)}); expected a "
            "<mesh filename=...> (for a primitive use a built-in such as box:0.05x0.15x0.2)"
        )
    raise reader.error(
        f"{where} has no <visual> or <collision> mesh; expected "
        '<visual><geometry><mesh filename="..."/></geometry></visual>'
    )


def _urdf_inertial(reader: XmlReader, inertial: ET.Element, where: str) -> FileInertial:
    element = f"{where} <inertial>"
    mass_elem = inertial.find("mass")
    if mass_elem is None:
        raise reader.error(
            f"{element} has no <mass value=...>; expected the mass in kg (or remove the "
            "<inertial> to use --mass or a density)"
        )
    mass = reader.positive(mass_elem.get("value"), f"{element} <mass value>", "kg")
    inertia_elem = inertial.find("inertia")
    if inertia_elem is None:
        raise reader.error(
            f"{element} has no <inertia>; expected <inertia ixx ixy ixz iyy iyz izz> in kg m^2"
        )
    values = {
        key: float(reader.numbers(inertia_elem.get(key), 1, f"{element} <inertia {key}>",
                                  "kg m^2")[0])
        for key in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
    }  # fmt: skip
    local = np.array(
        [
            [values["ixx"], values["ixy"], values["ixz"]],
            [values["ixy"], values["iyy"], values["iyz"]],
            [values["ixz"], values["iyz"], values["izz"]],
        ]
    )
    rotation, com = _urdf_origin(reader, inertial.find("origin"), element)
    inertia = reader.inertia(rotation @ local @ rotation.T, f"{element} <inertia>")
    return FileInertial(mass, com, inertia, element)

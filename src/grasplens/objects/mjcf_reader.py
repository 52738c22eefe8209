"""MJCF object files: one free ``<body>`` in the ``<worldbody>``, read into an ObjectDescription.

:func:`read_mjcf` refuses what would make the file more than one self-contained rigid object
(includes, frames, attachments, composites, child bodies, joints other than a free one, geoms
beside the body), picks the mesh geom that is the object's geometry (the one mesh geom, else the
one visual or the one colliding mesh geom), resolves its ``<asset><mesh>`` file through the
compiler's ``meshdir``/``assetdir`` and places it by the geom's pose and the asset's scale, and
takes the mass from the body's ``<inertial>`` or the mesh geom's ``mass``/``density``, as MuJoCo's
compiler would (``inertiafromgeom``, ``settotalmass``). Not for the attribute rules themselves
(see :mod:`~grasplens.objects.mjcf_settings`) nor for gripper models
(:mod:`grasplens.grippers.mjcf`).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Callable
from pathlib import Path

import numpy as np

from grasplens.objects.description_types import FileInertial, ObjectDescription
from grasplens.objects.mjcf_settings import MjcfCompiler, MjcfDefaults, mjcf_rotation, read_compiler
from grasplens.objects.xml_reader import XmlReader, mesh_scale, mesh_transform, named

__all__ = ["read_mjcf"]

# MJCF elements that pull in other files or generate bodies; an object file is self-contained.
_MJCF_UNSUPPORTED = ("include", "frame", "replicate", "attach", "composite", "flexcomp", "model")


def read_mjcf(reader: XmlReader, root: ET.Element) -> ObjectDescription:
    """The object an MJCF file describes (``root``: its parsed ``<mujoco>``, see the module
    docstring); a MeshError naming the file and element otherwise."""
    for elem in root.iter():
        if elem.tag in _MJCF_UNSUPPORTED:
            raise reader.error(
                f"has <{elem.tag}>, which an object file cannot use; expected one self-contained "
                "MJCF file with one <body> (paste included or attached content in)"
            )
    compiler = read_compiler(reader, root)
    defaults = MjcfDefaults(reader, root)
    body = _mjcf_body(reader, root)
    where = f"body {named(body)}"
    childclass = body.get("childclass")
    geoms, inertials = _mjcf_children(reader, body, defaults, childclass, where)
    lookups = [
        defaults.lookup(g, g.get("class") or childclass, f"{where} geom {named(g)}") for g in geoms
    ]
    chosen = _mjcf_mesh_geom(reader, geoms, lookups, where)
    mesh_path, transform = _mjcf_mesh(reader, root, defaults, geoms[chosen], lookups[chosen],
                                      compiler, where)  # fmt: skip
    element = f"{where} geom {named(geoms[chosen])}"

    inertial = None
    if inertials and compiler.inertiafromgeom != "true":
        inertial = _mjcf_inertial(reader, inertials[0], compiler, f"{where} <inertial>")
    geom_mass = geom_density = None
    if inertial is None and compiler.inertiafromgeom != "false":
        geom_mass, geom_density = _mjcf_geom_mass(reader, geoms, lookups, chosen, where)
    if compiler.settotalmass > 0:  # MuJoCo rescales the body to this total
        if inertial is not None:
            ratio = compiler.settotalmass / inertial.mass
            inertial = FileInertial(compiler.settotalmass, inertial.com,
                                    inertial.inertia * ratio, inertial.element)  # fmt: skip
        else:
            geom_mass, geom_density = compiler.settotalmass, None
    return ObjectDescription(
        path=reader.file,
        format="mjcf",
        declared_name=root.get("model"),
        mesh_path=mesh_path,
        mesh_element=element,
        transform=transform,
        inertial=inertial,
        geom_mass=geom_mass,
        geom_density=geom_density,
    )


def _mjcf_children(
    reader: XmlReader,
    body: ET.Element,
    defaults: MjcfDefaults,
    childclass: str | None,
    where: str,
) -> tuple[list[ET.Element], list[ET.Element]]:
    """The body's geoms and its inertial (at most one); refuses a child body and any joint
    but a free one."""
    geoms, inertials = [], []
    for child in body:
        tag = child.tag
        if tag == "body":
            raise reader.error(
                f"{where} has child body {named(child)}; expected a single rigid body"
            )
        if tag in ("joint", "freejoint"):
            get = defaults.lookup(child, child.get("class") or childclass, f"{where} joint")
            kind = "free" if tag == "freejoint" else get("type") or "hinge"
            if kind != "free":
                raise reader.error(
                    f"{where} has a {kind} joint {named(child)}; expected a free object "
                    "(<freejoint/> or no joint)"
                )
        elif tag == "inertial":
            inertials.append(child)
        elif tag == "geom":
            geoms.append(child)
    if len(inertials) > 1:
        raise reader.error(f"{where} has {len(inertials)} <inertial> elements; expected one")
    return geoms, inertials


def _mjcf_body(reader: XmlReader, root: ET.Element) -> ET.Element:
    """The one body of the worldbody; refuses geoms beside it and any other body."""
    bodies = []
    for world in root.findall("worldbody"):
        for child in world:
            if child.tag == "geom":
                raise reader.error(
                    f"<worldbody> has geom {named(child)} outside the object's body; expected "
                    "only the object's <body> (grasplens adds each context's surfaces itself)"
                )
            if child.tag == "body":
                bodies.append(child)
    if len(bodies) != 1:
        names = ", ".join(named(b) for b in bodies) or "none"
        raise reader.error(
            f"<worldbody> has {len(bodies)} bodies ({names}); expected one <body>: a single free "
            "object"
        )
    return bodies[0]


def _is_visual(get: Callable[[str], str | None]) -> bool:
    return get("contype") == "0" and get("conaffinity") == "0"


def _mjcf_mesh_geom(
    reader: XmlReader,
    geoms: list[ET.Element],
    lookups: list[Callable[[str], str | None]],
    where: str,
) -> int:
    """Index of the geom whose mesh is the object's geometry: the one mesh geom, else the one
    visual mesh geom (contype and conaffinity 0), else the one colliding mesh geom."""
    meshes = []
    for i, (geom, get) in enumerate(zip(geoms, lookups, strict=True)):
        kind = get("type") or "sphere"
        if kind == "mesh":
            meshes.append(i)
        elif get("mesh") is not None:
            raise reader.error(
                f"{where} geom {named(geom)} names mesh {get('mesh')!r} but has type {kind!r} "
                '(MuJoCo would fit a primitive to it); expected type="mesh"'
            )
    if not meshes:
        kinds = ", ".join(sorted({lookups[i]("type") or "sphere" for i in range(len(geoms))}))
        raise reader.error(
            f"{where} has no mesh geom ({'only ' + kinds if geoms else 'no geom'}); expected "
            '<geom type="mesh" mesh="..."/> (for a primitive use a built-in such as '
            "box:0.05x0.15x0.2)"
        )
    if len(meshes) == 1:
        return meshes[0]
    for group in ([i for i in meshes if _is_visual(lookups[i])],
                  [i for i in meshes if not _is_visual(lookups[i])]):  # fmt: skip
        if len(group) == 1:
            return group[0]
    names = ", ".join(named(geoms[i]) for i in meshes)
    raise reader.error(
        f"{where} has {len(meshes)} mesh geoms ({names}); expected one, or one visual mesh geom "
        '(contype="0" conaffinity="0") whose mesh is the whole object'
    )


def _mjcf_mesh(
    reader: XmlReader,
    root: ET.Element,
    defaults: MjcfDefaults,
    geom: ET.Element,
    get: Callable[[str], str | None],
    compiler: MjcfCompiler,
    where: str,
) -> tuple[Path, np.ndarray]:
    """The mesh file of ``geom`` and its (4, 4) transform into the body frame."""
    element = f"{where} geom {named(geom)}"
    name = get("mesh")
    if name is None:
        raise reader.error(f"{element} has type 'mesh' but no mesh attribute; expected mesh=...")
    asset = None
    for elem in (m for assets in root.findall("asset") for m in assets.findall("mesh")):
        file = elem.get("file")
        declared = elem.get("name") or (Path(file).stem if file else None)
        if declared == name:
            asset = elem
    if asset is None:
        raise reader.error(f"{element} names mesh {name!r}, which no <asset><mesh> defines")
    label = f"mesh {name!r}"
    if asset.get("file") is None:
        raise reader.error(
            f'{label} has no file attribute; expected file="..." (inline vertex/face meshes '
            "are not supported)"
        )
    file = asset.get("file", "")
    if compiler.strippath:
        file = Path(file).name
    base = reader.folder / Path(compiler.meshdir).expanduser()
    path = reader.mesh_file(file, base, f"{label} file")
    get_asset = defaults.lookup(asset, asset.get("class"), label)
    scale = mesh_scale(reader, get_asset("scale"), f"{label} scale")
    if get("fromto") is not None:
        raise reader.error(f"{element} has fromto; expected pos and an orientation for a mesh")
    position = reader.numbers(get("pos"), 3, f"{element} pos", "metres", default=(0.0, 0.0, 0.0))
    rotation = mjcf_rotation(reader, get, element, compiler)
    return path, mesh_transform(rotation, position, scale)


def _mjcf_inertial(
    reader: XmlReader, inertial: ET.Element, compiler: MjcfCompiler, where: str
) -> FileInertial:
    mass = reader.positive(inertial.get("mass"), f"{where} mass", "kg")
    com = reader.numbers(inertial.get("pos"), 3, f"{where} pos", "metres, body frame")
    diag, full = inertial.get("diaginertia"), inertial.get("fullinertia")
    if (diag is None) == (full is None):
        raise reader.error(
            f"{where} has {'both' if diag is not None else 'neither'} diaginertia "
            f"{'and' if diag is not None else 'nor'} fullinertia; expected one of them (kg m^2)"
        )
    if diag is not None:
        local = np.diag(reader.numbers(diag, 3, f"{where} diaginertia", "kg m^2"))
    else:
        xx, yy, zz, xy, xz, yz = reader.numbers(full, 6, f"{where} fullinertia",
                                                "ixx iyy izz ixy ixz iyz, kg m^2")  # fmt: skip
        local = np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])
    rotation = mjcf_rotation(reader, inertial.get, where, compiler)
    inertia = reader.inertia(rotation @ local @ rotation.T, where)
    return FileInertial(mass, com, inertia, where)


def _mjcf_geom_mass(
    reader: XmlReader,
    geoms: list[ET.Element],
    lookups: list[Callable[[str], str | None]],
    chosen: int,
    where: str,
) -> tuple[float | None, float | None]:
    """(mass, density) the mesh geom gives the body without an inertial, as MuJoCo sums them
    over the body's geoms; (None, None) when no geom states a mass or density."""
    stated: list[tuple[float | None, float | None]] = []
    for geom, get in zip(geoms, lookups, strict=True):
        label = f"{where} geom {named(geom)}"
        values = []
        for key, unit in (("mass", "kg"), ("density", "kg/m^3")):
            text = get(key)
            number = None if text is None else float(reader.numbers(text, 1, f"{label} {key}",
                                                                    unit)[0])  # fmt: skip
            if number is not None and number < 0:
                raise reader.error(f"{label} {key} is {text!r}; expected a value >= 0 ({unit})")
            values.append(number)
        stated.append((values[0], values[1]))
    if all(m is None and d is None for m, d in stated):
        return None, None  # MuJoCo would use its default 1000 kg/m^3: the file says nothing
    # A geom adds mass unless it states zero (its mass wins over its density, as in MuJoCo).
    adds = [i for i, (m, d) in enumerate(stated) if (m if m is not None else d) != 0.0]
    if adds and adds != [chosen]:
        others = ", ".join(named(geoms[i]) for i in adds if i != chosen)
        raise reader.error(
            f"{where} has no <inertial>, and geoms besides the mesh geom "
            f"{named(geoms[chosen])} add mass ({others}); expected an <inertial mass pos "
            'diaginertia>, or a mass or density on the mesh geom only (mass="0" on the others)'
        )
    mass, density = stated[chosen]
    if not adds or (mass is None and density is None):
        return None, None  # every geom states zero, or the mesh geom states nothing
    return (mass, None) if mass is not None else (None, density)

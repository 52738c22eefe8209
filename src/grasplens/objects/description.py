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
"""

from __future__ import annotations

import os
import re
import xml.etree.ElementTree as ET
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import trimesh
from scipy.spatial.transform import Rotation

from grasplens.errors import MeshError
from grasplens.geometry.se3 import quat_to_matrix
from grasplens.objects.mass import DEFAULT_DENSITY, MassProperties, mass_properties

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
#: Largest object file accepted, bytes: one object's description is a few kB.
MAX_DESCRIPTION_BYTES = 4 * 2**20

# MJCF elements that pull in other files or generate bodies; an object file is self-contained.
_MJCF_UNSUPPORTED = ("include", "frame", "replicate", "attach", "composite", "flexcomp", "model")
_ORIENTATIONS = ("quat", "axisangle", "euler", "xyaxes", "zaxis")
_BOOL = {"true": True, "false": False}


@dataclass(frozen=True, eq=False)
class FileInertial:
    """Mass properties an object file states.

    mass : kg. com : (3,) float, metres, object frame.
    inertia : (3, 3) float, kg m^2, about ``com``, object-frame axes.
    element : where the file states them (for messages), e.g. ``"link 'base' <inertial>"``.
    """

    mass: float
    com: np.ndarray
    inertia: np.ndarray
    element: str


@dataclass(frozen=True, eq=False)
class ObjectDescription:
    """What an object file says about its object (see :func:`read_description`).

    path : the object file, absolute. format : ``"urdf"`` or ``"mjcf"``.
    declared_name : the URDF robot name or the MJCF model name; None when absent.
    mesh_path : the mesh file of the geometry, absolute.
    mesh_element : where the file names it, e.g. ``"link 'base' <visual>"``.
    transform : (4, 4) float, mesh file coordinates (metres) to the object frame: the scale,
        then the element's origin.
    inertial : the file's inertial, or None.
    geom_mass : kg, MJCF only: the mesh geom's mass when the body has no inertial.
    geom_density : kg/m^3, MJCF only: the mesh geom's density when the body has no inertial
        and the geom gives no mass.
    """

    path: Path
    format: str
    declared_name: str | None
    mesh_path: Path
    mesh_element: str
    transform: np.ndarray
    inertial: FileInertial | None = None
    geom_mass: float | None = None
    geom_density: float | None = None

    @property
    def states_mass(self) -> bool:
        """Whether the file gives the object's mass (an inertial, a geom mass or density)."""
        return any(v is not None for v in (self.inertial, self.geom_mass, self.geom_density))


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
    reader = _Reader(file)
    root = reader.parse()
    if root.tag == "robot":
        return _read_urdf(reader, root)
    if root.tag == "mujoco":
        return _read_mjcf(reader, root)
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


# ------------------------------------------------------------------------------------- reading
class _Reader:
    """Parsing helpers that name the file in every error."""

    def __init__(self, file: Path) -> None:
        self.file = file
        self.folder = file.parent

    def error(self, message: str) -> MeshError:
        return MeshError(f"{str(self.file)!r}: {message}")

    def parse(self) -> ET.Element:
        if not self.file.is_file():
            raise self.error("object file does not exist; expected a URDF or MJCF file")
        size = self.file.stat().st_size
        if size > MAX_DESCRIPTION_BYTES:
            raise self.error(
                f"object file has {size:,} bytes, more than the limit of "
                f"{MAX_DESCRIPTION_BYTES:,}; expected the description of one object"
            )
        try:
            data = self.file.read_bytes()
        except OSError as exc:
            raise self.error(f"cannot be read: {exc}") from exc
        if re.search(rb"<!\s*(DOCTYPE|ENTITY)", data, flags=re.IGNORECASE):
            raise self.error(
                "declares a DTD or entities (<!DOCTYPE>/<!ENTITY>); expected plain XML (object "
                "files are untrusted, and entities are never expanded)"
            )
        try:
            root = ET.fromstring(data)
        except ET.ParseError as exc:
            raise self.error(
                f"is not well-formed XML ({exc}); expected a URDF or MJCF file"
            ) from exc
        for elem in root.iter():
            if isinstance(elem.tag, str) and elem.tag.startswith("{"):
                raise self.error(
                    f"has a namespaced element <{elem.tag}> (xacro?); expected a plain URDF or "
                    "MJCF file (expand a xacro file first: xacro in.urdf.xacro > out.urdf)"
                )
        return root

    def numbers(
        self,
        value: str | None,
        count: int | tuple[int, ...],
        where: str,
        unit: str,
        *,
        default: tuple[float, ...] | None = None,
    ) -> np.ndarray:
        """``value`` as whitespace-separated finite numbers, ``count`` of them."""
        counts = (count,) if isinstance(count, int) else count
        if value is None:
            if default is None:
                raise self.error(f"{where} is missing; expected {_count_text(counts)} ({unit})")
            return np.asarray(default, dtype=float)
        try:
            out = np.asarray([float(v) for v in value.split()], dtype=float)
        except ValueError:
            out = np.asarray([np.nan])
        if len(out) not in counts or not np.isfinite(out).all():
            raise self.error(f"{where} is {value!r}; expected {_count_text(counts)} ({unit})")
        return out

    def positive(self, value: str | None, where: str, unit: str) -> float:
        number = float(self.numbers(value, 1, where, unit)[0])
        if number <= 0:
            raise self.error(f"{where} is {value!r}; expected a value > 0 ({unit})")
        return number

    def mesh_file(self, value: str | None, folder: Path, where: str) -> Path:
        """The mesh file ``value`` names, resolved against ``folder``; it must exist."""
        if value is None or not value.strip():
            raise self.error(f"{where} names no mesh file; expected a path relative to the file")
        text = value.strip()
        if text.startswith("file://"):
            text = text[len("file://") :]
        elif "://" in text:
            scheme = text.split("://", 1)[0]
            raise self.error(
                f"{where} names mesh {value!r}, a {scheme}:// URI; expected a path relative to "
                f"the file (grasplens resolves no ROS packages: replace '{scheme}://<package>/' "
                "by the path from this file's folder)"
            )
        mesh = Path(os.path.normpath(folder / Path(text).expanduser()))
        if not mesh.is_file():
            raise self.error(
                f"{where} names mesh {value!r}, which does not exist at {str(mesh)!r}; expected "
                "a mesh file (paths are relative to the object file's folder)"
            )
        return mesh

    def inertia(self, inertia: np.ndarray, where: str) -> np.ndarray:
        """``inertia`` if it is a physical inertia (MuJoCo's checks); an error otherwise."""
        moments = np.sort(np.linalg.eigvalsh(inertia))
        text = ", ".join(f"{m:.4g}" for m in moments)
        if not np.isfinite(moments).all() or moments[0] <= 0:
            raise self.error(
                f"{where} has principal moments {text}; expected positive values (kg m^2)"
            )
        if moments[0] + moments[1] < moments[2] * (1 - 1e-9):
            raise self.error(
                f"{where} has principal moments {text}, which break the triangle inequality "
                "(the two smallest must sum to at least the largest, as for any rigid body); "
                "expected a physical inertia"
            )
        return inertia


def _count_text(counts: tuple[int, ...]) -> str:
    words = " or ".join(str(c) for c in counts)
    return f"{words} number{'s' if counts != (1,) else ''}"


def _transform(rotation: np.ndarray, position: np.ndarray, scale: np.ndarray) -> np.ndarray:
    matrix = np.eye(4)
    matrix[:3, :3] = rotation @ np.diag(scale)
    matrix[:3, 3] = position
    return matrix


def _scale(reader: _Reader, value: str | None, where: str) -> np.ndarray:
    scale = reader.numbers(value, (1, 3), where, "positive factors", default=(1.0, 1.0, 1.0))
    if (scale <= 0).any():
        raise reader.error(
            f"{where} is {value!r}; expected positive factors (mirroring is refused)"
        )
    return np.broadcast_to(scale, 3).astype(float)


def _named(elem: ET.Element) -> str:
    return repr(elem.get("name", "(unnamed)"))


# ---------------------------------------------------------------------------------------- URDF
def _read_urdf(reader: _Reader, root: ET.Element) -> ObjectDescription:
    links = root.findall("link")
    if len(links) != 1:
        names = ", ".join(_named(link) for link in links) or "none"
        raise reader.error(
            f"<robot> has {len(links)} <link> elements ({names}); expected one link: a single "
            "rigid object"
        )
    link = links[0]
    where = f"link {_named(link)}"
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


def _urdf_origin(reader: _Reader, origin: ET.Element | None, where: str) -> tuple[np.ndarray, ...]:
    """(rotation (3, 3), position (3,) metres) of a URDF ``<origin xyz rpy>`` (rpy: radians,
    fixed axes x, y, z)."""
    if origin is None:
        return np.eye(3), np.zeros(3)
    xyz = reader.numbers(origin.get("xyz"), 3, f"{where} <origin xyz>", "metres",
                         default=(0.0, 0.0, 0.0))  # fmt: skip
    rpy = reader.numbers(origin.get("rpy"), 3, f"{where} <origin rpy>", "radians",
                         default=(0.0, 0.0, 0.0))  # fmt: skip
    return Rotation.from_euler("xyz", rpy).as_matrix(), xyz


def _urdf_mesh(reader: _Reader, link: ET.Element, where: str) -> tuple[Path, str, np.ndarray]:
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
            scale = _scale(reader, mesh.get("scale"), f"{element} <mesh scale>")
            rotation, position = _urdf_origin(reader, elem.find("origin"), element)
            return path, element, _transform(rotation, position, scale)
    if primitives:
        raise reader.error(
            f"{where} has only primitive geometry ({', '.join(primitives)}); expected a "
            "<mesh filename=...> (for a primitive use a built-in such as box:0.05x0.15x0.2)"
        )
    raise reader.error(
        f"{where} has no <visual> or <collision> mesh; expected "
        '<visual><geometry><mesh filename="..."/></geometry></visual>'
    )


def _urdf_inertial(reader: _Reader, inertial: ET.Element, where: str) -> FileInertial:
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


# ---------------------------------------------------------------------------------------- MJCF
@dataclass(frozen=True)
class _Compiler:
    angle_scale: float = np.pi / 180.0  # MJCF's default angle unit is the degree
    eulerseq: str = "xyz"
    meshdir: str | None = None
    assetdir: str | None = None
    strippath: bool = False
    inertiafromgeom: str = "auto"
    settotalmass: float = -1.0


def _compiler(reader: _Reader, root: ET.Element) -> _Compiler:
    """The compiler settings, later ``<compiler>`` attributes overriding earlier ones."""
    settings: dict[str, str] = {}
    for elem in root.findall("compiler"):
        settings.update(elem.attrib)
    angle = settings.get("angle", "degree")
    if angle not in ("degree", "radian"):
        raise reader.error(f"<compiler angle> is {angle!r}; expected 'degree' or 'radian'")
    seq = settings.get("eulerseq", "xyz")
    if len(seq) != 3 or any(c not in "xyzXYZ" for c in seq):
        raise reader.error(f"<compiler eulerseq> is {seq!r}; expected 3 of x, y, z, X, Y, Z")
    strip = settings.get("strippath", "false")
    inertiafromgeom = settings.get("inertiafromgeom", "auto")
    for key, value, allowed in (
        ("strippath", strip, ("true", "false")),
        ("inertiafromgeom", inertiafromgeom, ("auto", "true", "false")),
    ):
        if value not in allowed:
            raise reader.error(f"<compiler {key}> is {value!r}; expected one of {allowed}")
    total = settings.get("settotalmass")
    return _Compiler(
        angle_scale=np.pi / 180.0 if angle == "degree" else 1.0,
        eulerseq=seq,
        meshdir=settings.get("meshdir"),
        assetdir=settings.get("assetdir"),
        strippath=_BOOL[strip],
        inertiafromgeom=inertiafromgeom,
        settotalmass=-1.0
        if total is None
        else float(reader.numbers(total, 1, "<compiler settotalmass>", "kg")[0]),
    )


class _Defaults:
    """MJCF default classes: attribute values per class and element tag, inherited."""

    def __init__(self, reader: _Reader, root: ET.Element) -> None:
        self.reader = reader
        self.parent: dict[str, str | None] = {}
        self.values: dict[tuple[str, str], dict[str, str]] = {}
        stack: list[tuple[ET.Element, str | None]] = [(d, None) for d in root.findall("default")]
        while stack:  # iterative: a crafted deep file cannot exhaust the stack
            elem, parent = stack.pop()
            name = elem.get("class", "main" if parent is None else None)
            if name is None:
                raise reader.error('a nested <default> has no class; expected class="name"')
            self.parent[name] = parent
            for child in elem:
                if not isinstance(child.tag, str):
                    continue
                if child.tag == "default":
                    stack.append((child, name))
                else:
                    self.values[(name, child.tag)] = dict(child.attrib)

    def lookup(self, elem: ET.Element, cls: str | None, where: str) -> Callable[[str], str | None]:
        """A function: attribute name -> its value on ``elem`` or from class ``cls``'s chain."""
        chain: list[str] = []
        name: str | None = cls or "main"
        if cls is not None and cls not in self.parent:
            raise self.reader.error(
                f"{where} uses default class {cls!r}, which no <default> defines; expected one "
                f"of {', '.join(map(repr, self.parent)) or 'none'}"
            )
        while name is not None and name in self.parent and name not in chain:
            chain.append(name)
            name = self.parent[name]
        tables = [elem.attrib] + [self.values.get((c, elem.tag), {}) for c in chain]

        def get(attr: str) -> str | None:
            for table in tables:
                if attr in table:
                    return table[attr]
            return None

        return get


def _mjcf_rotation(
    reader: _Reader, get: Callable[[str], str | None], where: str, compiler: _Compiler
) -> np.ndarray:
    """(3, 3) rotation of an MJCF element's orientation attribute (identity when none)."""
    given = [key for key in _ORIENTATIONS if get(key) is not None]
    if len(given) > 1:
        raise reader.error(
            f"{where} has orientations {', '.join(given)}; expected at most one of them"
        )
    if not given:
        return np.eye(3)
    key = given[0]
    label = f"{where} {key}"
    value = get(key)
    if key == "quat":
        quat = reader.numbers(value, 4, label, "w x y z")
        if np.linalg.norm(quat) < 1e-12:
            raise reader.error(f"{label} is {value!r}; expected a non-zero quaternion")
        return quat_to_matrix(quat / np.linalg.norm(quat))
    if key == "axisangle":
        axis_angle = reader.numbers(value, 4, label, "axis x y z, angle")
        axis = axis_angle[:3]
        if np.linalg.norm(axis) < 1e-12:
            raise reader.error(f"{label} is {value!r}; expected a non-zero axis")
        angle = axis_angle[3] * compiler.angle_scale
        return Rotation.from_rotvec(axis / np.linalg.norm(axis) * angle).as_matrix()
    if key == "euler":
        angles = reader.numbers(value, 3, label, "angles") * compiler.angle_scale
        # MJCF: lower case = axes that move with the frame; scipy: upper case = intrinsic.
        return Rotation.from_euler(compiler.eulerseq.swapcase(), angles).as_matrix()
    if key == "xyaxes":
        axes = reader.numbers(value, 6, label, "x axis, y axis")
        x, y = axes[:3], axes[3:]
        y = y - x * (x @ y) / max(x @ x, 1e-300)
        if np.linalg.norm(x) < 1e-12 or np.linalg.norm(y) < 1e-12:
            raise reader.error(f"{label} is {value!r}; expected two non-parallel axes")
        x, y = x / np.linalg.norm(x), y / np.linalg.norm(y)
        return np.column_stack([x, y, np.cross(x, y)])
    z = reader.numbers(value, 3, label, "z axis")
    if np.linalg.norm(z) < 1e-12:
        raise reader.error(f"{label} is {value!r}; expected a non-zero axis")
    rotation, _ = Rotation.align_vectors([z / np.linalg.norm(z)], [[0.0, 0.0, 1.0]])
    return rotation.as_matrix()


def _read_mjcf(reader: _Reader, root: ET.Element) -> ObjectDescription:
    for elem in root.iter():
        if elem.tag in _MJCF_UNSUPPORTED:
            raise reader.error(
                f"has <{elem.tag}>, which an object file cannot use; expected one self-contained "
                "MJCF file with one <body> (paste included or attached content in)"
            )
    compiler = _compiler(reader, root)
    defaults = _Defaults(reader, root)
    body = _mjcf_body(reader, root)
    where = f"body {_named(body)}"
    childclass = body.get("childclass")
    geoms, inertials = [], []
    for child in body:
        tag = child.tag
        if tag == "body":
            raise reader.error(
                f"{where} has child body {_named(child)}; expected a single rigid body"
            )
        if tag in ("joint", "freejoint"):
            get = defaults.lookup(child, child.get("class") or childclass, f"{where} joint")
            kind = "free" if tag == "freejoint" else get("type") or "hinge"
            if kind != "free":
                raise reader.error(
                    f"{where} has a {kind} joint {_named(child)}; expected a free object "
                    "(<freejoint/> or no joint)"
                )
        elif tag == "inertial":
            inertials.append(child)
        elif tag == "geom":
            geoms.append(child)
    if len(inertials) > 1:
        raise reader.error(f"{where} has {len(inertials)} <inertial> elements; expected one")
    lookups = [
        defaults.lookup(g, g.get("class") or childclass, f"{where} geom {_named(g)}") for g in geoms
    ]
    chosen = _mjcf_mesh_geom(reader, geoms, lookups, where)
    mesh_path, transform = _mjcf_mesh(reader, root, defaults, geoms[chosen], lookups[chosen],
                                      compiler, where)  # fmt: skip
    element = f"{where} geom {_named(geoms[chosen])}"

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


def _mjcf_body(reader: _Reader, root: ET.Element) -> ET.Element:
    """The one body of the worldbody; refuses geoms beside it and any other body."""
    bodies = []
    for world in root.findall("worldbody"):
        for child in world:
            if child.tag == "geom":
                raise reader.error(
                    f"<worldbody> has geom {_named(child)} outside the object's body; expected "
                    "only the object's <body> (grasplens adds each context's surfaces itself)"
                )
            if child.tag == "body":
                bodies.append(child)
    if len(bodies) != 1:
        names = ", ".join(_named(b) for b in bodies) or "none"
        raise reader.error(
            f"<worldbody> has {len(bodies)} bodies ({names}); expected one <body>: a single free "
            "object"
        )
    return bodies[0]


def _is_visual(get: Callable[[str], str | None]) -> bool:
    return get("contype") == "0" and get("conaffinity") == "0"


def _mjcf_mesh_geom(
    reader: _Reader,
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
                f"{where} geom {_named(geom)} names mesh {get('mesh')!r} but has type {kind!r} "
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
    names = ", ".join(_named(geoms[i]) for i in meshes)
    raise reader.error(
        f"{where} has {len(meshes)} mesh geoms ({names}); expected one, or one visual mesh geom "
        '(contype="0" conaffinity="0") whose mesh is the whole object'
    )


def _mjcf_mesh(
    reader: _Reader,
    root: ET.Element,
    defaults: _Defaults,
    geom: ET.Element,
    get: Callable[[str], str | None],
    compiler: _Compiler,
    where: str,
) -> tuple[Path, np.ndarray]:
    """The mesh file of ``geom`` and its (4, 4) transform into the body frame."""
    element = f"{where} geom {_named(geom)}"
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
    folder = compiler.meshdir if compiler.meshdir is not None else compiler.assetdir
    base = reader.folder / Path(folder or "").expanduser()
    path = reader.mesh_file(file, base, f"{label} file")
    get_asset = defaults.lookup(asset, asset.get("class"), label)
    scale = _scale(reader, get_asset("scale"), f"{label} scale")
    if get("fromto") is not None:
        raise reader.error(f"{element} has fromto; expected pos and an orientation for a mesh")
    position = reader.numbers(get("pos"), 3, f"{element} pos", "metres", default=(0.0, 0.0, 0.0))
    rotation = _mjcf_rotation(reader, get, element, compiler)
    return path, _transform(rotation, position, scale)


def _mjcf_inertial(
    reader: _Reader, inertial: ET.Element, compiler: _Compiler, where: str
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
    rotation = _mjcf_rotation(reader, inertial.get, where, compiler)
    inertia = reader.inertia(rotation @ local @ rotation.T, where)
    return FileInertial(mass, com, inertia, where)


def _mjcf_geom_mass(
    reader: _Reader,
    geoms: list[ET.Element],
    lookups: list[Callable[[str], str | None]],
    chosen: int,
    where: str,
) -> tuple[float | None, float | None]:
    """(mass, density) the mesh geom gives the body without an inertial, as MuJoCo sums them
    over the body's geoms; (None, None) when no geom states a mass or density."""
    stated: list[tuple[float | None, float | None]] = []
    for geom, get in zip(geoms, lookups, strict=True):
        label = f"{where} geom {_named(geom)}"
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
        others = ", ".join(_named(geoms[i]) for i in adds if i != chosen)
        raise reader.error(
            f"{where} has no <inertial>, and geoms besides the mesh geom "
            f"{_named(geoms[chosen])} add mass ({others}); expected an <inertial mass pos "
            'diaginertia>, or a mass or density on the mesh geom only (mass="0" on the others)'
        )
    mass, density = stated[chosen]
    if not adds or (mass is None and density is None):
        return None, None  # every geom states zero, or the mesh geom states nothing
    return (mass, None) if mass is not None else (None, density)

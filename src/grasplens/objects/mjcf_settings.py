"""MJCF attribute rules for object files: compiler settings, default classes, orientations.

:func:`read_compiler` collects the ``<compiler>`` settings that change what an object file means
(angle unit, ``eulerseq``, ``meshdir``/``assetdir``, ``strippath``, ``inertiafromgeom``,
``settotalmass``); :class:`MjcfDefaults` resolves an element's attributes through its
``<default>`` class chain; :func:`mjcf_rotation` turns any of MJCF's orientation forms (``quat``,
``axisangle``, ``euler``, ``xyaxes``, ``zaxis``) into a rotation matrix. Not for choosing the
body, mesh or mass of the object (see :mod:`~grasplens.objects.mjcf_reader`).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from grasplens.geometry.se3 import quat_to_matrix
from grasplens.objects.xml_reader import XmlReader

__all__ = ["MjcfCompiler", "MjcfDefaults", "mjcf_rotation", "read_compiler"]

_ORIENTATIONS = ("quat", "axisangle", "euler", "xyaxes", "zaxis")
_BOOL = {"true": True, "false": False}


@dataclass(frozen=True)
class MjcfCompiler:
    angle_scale: float = np.pi / 180.0  # MJCF's default angle unit is the degree
    eulerseq: str = "xyz"
    # The folder the compiler reads meshes from, relative to the file ("": the file's folder).
    meshdir: str = ""
    strippath: bool = False
    inertiafromgeom: str = "auto"
    settotalmass: float = -1.0


def read_compiler(reader: XmlReader, root: ET.Element) -> MjcfCompiler:
    """The compiler settings, later ``<compiler>`` attributes overriding earlier ones.

    The mesh folder is set element by element, as MuJoCo's compiler sets it: an ``assetdir``
    sets it, a ``meshdir`` in the same or a later element overrides it, and a later ``assetdir``
    overrides that again.
    """
    settings: dict[str, str] = {}
    meshdir = ""
    for elem in root.findall("compiler"):
        settings.update(elem.attrib)
        meshdir = elem.get("meshdir", elem.get("assetdir", meshdir))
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
    return MjcfCompiler(
        angle_scale=np.pi / 180.0 if angle == "degree" else 1.0,
        eulerseq=seq,
        meshdir=meshdir,
        strippath=_BOOL[strip],
        inertiafromgeom=inertiafromgeom,
        settotalmass=-1.0
        if total is None
        else float(reader.numbers(total, 1, "<compiler settotalmass>", "kg")[0]),
    )


class MjcfDefaults:
    """MJCF default classes: attribute values per class and element tag, inherited."""

    def __init__(self, reader: XmlReader, root: ET.Element) -> None:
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


def mjcf_rotation(
    reader: XmlReader, get: Callable[[str], str | None], where: str, compiler: MjcfCompiler
) -> np.ndarray:
    """(3, 3) rotation of an MJCF element's orientation attribute (identity when none)."""
    given = [key for key in _ORIENTATIONS if get(key) is not None]
    if len(given) > 1:
        raise reader.error(
            f"{where} has orientations {', '.join(given)}; expected at most one of them"
        )
    if not given:
        return np.eye(3)
    from scipy.spatial.transform import Rotation  # on use: scipy.spatial takes a while to load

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

"""User context files: a :class:`~grasplens.sim.contexts.Context` written as TOML.

``--context path/to/context.toml`` (any value ending in ``.toml``) reads one. The file is data
only: it is parsed with :mod:`tomllib` and checked key by key, every error a one-line
:class:`~grasplens.errors.ConfigError` naming the file and the key (``'ctx.toml':
elements[1].size: expected 3 positive numbers (half-extents, m), got [0.1, -1]``); nothing in it
is executed or imported, and it references no other file. The schema (all lengths in metres,
all poses in the world frame)::

    name = "beside_box"          # stored context name (letters, digits, _ -; not a built-in kind)
    gravity = 9.81               # m/s^2 along world -z, 0 to 100 (default 9.81)
    lift_height = 0.10           # m the gripper rises after closing, (0, 10] (default 0.10)
    placement = "free"           # or a table: { stable_pose = 0, support_height = 0.0 }
                                 #          or { pose = { position = [...], quaternion = [...] } }

    [[elements]]                 # 0 to 64 of them, added in this order
    type = "plane"               # plane (solid below its z = 0), box or mesh (convex)
    name = "floor"               # geom name (default: type + index, e.g. "box1")
    pose = { position = [0, 0, 0], quaternion = [1, 0, 0, 0] }  # or rpy = [roll, pitch, yaw]
    friction = 0.3               # sliding friction, 0 to 10 (default 0.3)

    [[elements]]
    type = "box"
    size = [0.02, 0.10, 0.05]    # half-extents (box only, required)
    pose = { position = [0.12, 0, 0.05] }

    [[elements]]
    type = "mesh"
    vertices = [[0, 0, 0], [0.1, 0, 0], [0, 0.1, 0], [0, 0, 0.1]]  # mesh only, 4 to 10,000
    faces = [[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]]           # optional (default: hull)

``rpy`` is roll about x, then pitch about y, then yaw about z, all about the world axes
(R = Rz(yaw) Ry(pitch) Rx(roll)), in radians. Not for built-in kinds (``table:K``, ...; see
:mod:`grasplens.sim.contexts`).
"""

from __future__ import annotations

import hashlib
import math
import os
import re
import tomllib
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from grasplens._numbers import is_finite_number
from grasplens.errors import ConfigError
from grasplens.geometry.se3 import SE3, matrix_to_quat
from grasplens.sim.contexts import (
    CONTEXT_KINDS,
    DEFAULT_TABLE_FRICTION,
    GRAVITY,
    LIFT_HEIGHT,
    MAX_FRICTION,
    Box,
    Context,
    MeshElement,
    Placement,
    Plane,
    is_context_file,
    parse_context,
)

__all__ = [
    "MAX_CONTEXT_FILE_BYTES",
    "MAX_ELEMENTS",
    "MAX_LENGTH",
    "MAX_MESH_VERTICES",
    "ContextFile",
    "load_context_file",
    "read_context_file",
    "resolve_context",
]

#: Larger files are refused before they are parsed.
MAX_CONTEXT_FILE_BYTES = 1 << 20
#: The most elements one file lists.
MAX_ELEMENTS = 64
#: The most vertices (and faces) of one mesh element.
MAX_MESH_VERTICES = 10_000
#: m: the largest coordinate, half-extent or vertex coordinate a file may give.
MAX_LENGTH = 100.0
_MAX_GRAVITY = 100.0  # m/s^2
_MAX_LIFT = 10.0  # m
_MAX_STABLE_POSE = 1000
_NAME = re.compile(r"[A-Za-z][A-Za-z0-9_-]{0,63}")
_TOP_KEYS = ("name", "gravity", "lift_height", "placement", "elements")
_ELEMENT_KEYS = {
    "plane": ("type", "name", "pose", "friction"),
    "box": ("type", "name", "pose", "friction", "size"),
    "mesh": ("type", "name", "pose", "friction", "vertices", "faces"),
}


@dataclass(frozen=True)
class ContextFile:
    """A context file as read: the context, the file's absolute path and its bytes' sha256."""

    context: Context
    path: str
    sha256: str


class _Reader:
    """Checks of one file's values; every error names the file and the key."""

    def __init__(self, path: str):
        self.path = path

    def error(self, key: str, expected: str, value: Any = None, *, got: bool = True) -> ConfigError:
        shown = f", got {_show(value)}" if got else ""
        return ConfigError(f"{self.path!r}: {key}: expected {expected}{shown}")

    def keys(self, table: dict, allowed: tuple[str, ...], where: str) -> None:
        for key in table:
            if key not in allowed:
                label = f"{where}.{key}" if where else key
                raise self.error(
                    label, f"one of the keys {', '.join(allowed)} (unknown key)", got=False
                )

    def number(self, value: Any, key: str, low: float, high: float, what: str) -> float:
        if not is_finite_number(value) or not low <= float(value) <= high:
            raise self.error(key, what, value)
        return float(value)

    def vector(
        self, value: Any, key: str, n: int, what: str, ok: Callable[[float], bool]
    ) -> list[float]:
        if not (isinstance(value, list) and len(value) == n and all(map(is_finite_number, value))):
            raise self.error(key, what, value)
        numbers = [float(v) for v in value]
        if not all(ok(v) for v in numbers):
            raise self.error(key, what, value)
        return numbers

    def pose(self, value: Any, key: str) -> SE3:
        if not isinstance(value, dict):
            raise self.error(key, "a table {position = [x, y, z], quaternion or rpy}", value)
        self.keys(value, ("position", "quaternion", "rpy"), key)
        position = self.vector(
            value.get("position", [0.0, 0.0, 0.0]),
            f"{key}.position",
            3,
            f"3 numbers (m) within ±{MAX_LENGTH:g}",
            lambda v: abs(v) <= MAX_LENGTH,
        )
        if "quaternion" in value and "rpy" in value:
            raise self.error(key, "either quaternion or rpy, not both", got=False)
        if "rpy" in value:
            rpy = self.vector(
                value["rpy"], f"{key}.rpy", 3, "3 angles (rad): roll, pitch, yaw", math.isfinite
            )
            quat = matrix_to_quat(_rpy_matrix(*rpy))
        else:
            given = self.vector(
                value.get("quaternion", [1.0, 0.0, 0.0, 0.0]),
                f"{key}.quaternion",
                4,
                "4 numbers w, x, y, z, not all 0",
                lambda v: abs(v) <= 1e6,
            )
            if not any(given):
                raise self.error(f"{key}.quaternion", "4 numbers w, x, y, z, not all 0", given)
            quat = np.asarray(given) / np.linalg.norm(given)
        w, x, y, z = (float(q) for q in quat)
        return SE3(pos=(position[0], position[1], position[2]), quat=(w, x, y, z))

    def name(self, value: Any, key: str) -> str:
        if not isinstance(value, str) or not _NAME.fullmatch(value):
            raise self.error(key, "a letter, then up to 63 letters, digits, '_' or '-'", value)
        return value


def _show(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 80 else text[:77] + "..."


def _rpy_matrix(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """(3, 3) R = Rz(yaw) Ry(pitch) Rx(roll)."""
    cr, sr, cp, sp, cy, sy = (f(a) for a in (roll, pitch, yaw) for f in (math.cos, math.sin))
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return rz @ ry @ rx


def _placement(r: _Reader, value: Any) -> Placement:
    if value == "free":
        return Placement.free()
    expected = "'free' or a table with stable_pose (and support_height) or pose"
    if not isinstance(value, dict):
        raise r.error("placement", expected, value)
    r.keys(value, ("stable_pose", "support_height", "pose"), "placement")
    if "pose" in value:
        if len(value) > 1:
            raise r.error("placement", "pose alone (no stable_pose, support_height)", got=False)
        return Placement.at(r.pose(value["pose"], "placement.pose"))
    if "stable_pose" not in value:
        raise r.error("placement", expected, value)
    index = value["stable_pose"]
    if isinstance(index, bool) or not isinstance(index, int) or not 0 <= index <= _MAX_STABLE_POSE:
        raise r.error(
            "placement.stable_pose", "a stable-pose index 0, 1, ... (0 = most probable)", index
        )
    height = r.number(
        value.get("support_height", 0.0),
        "placement.support_height",
        -MAX_LENGTH,
        MAX_LENGTH,
        f"the support's top z (m) within ±{MAX_LENGTH:g}",
    )
    return Placement.resting(index, height)


def _element(r: _Reader, value: Any, i: int, names: set[str]) -> Plane | Box | MeshElement:
    key = f"elements[{i}]"
    if not isinstance(value, dict):
        raise r.error(key, "a table with type = 'plane', 'box' or 'mesh'", value)
    kind = value.get("type")
    if kind not in _ELEMENT_KEYS:
        raise r.error(f"{key}.type", "'plane', 'box' or 'mesh'", kind)
    r.keys(value, _ELEMENT_KEYS[kind], key)
    name = r.name(value.get("name", f"{kind}{i}"), f"{key}.name")
    if name.startswith("object"):
        raise r.error(f"{key}.name", "a name not starting with 'object' (the object's)", name)
    if name in names:
        raise r.error(f"{key}.name", "a name no earlier element has", name)
    names.add(name)
    pose = r.pose(value.get("pose", {}), f"{key}.pose")
    friction = r.number(
        value.get("friction", DEFAULT_TABLE_FRICTION),
        f"{key}.friction",
        0.0,
        MAX_FRICTION,
        f"a sliding friction from 0 to {MAX_FRICTION:g}",
    )
    if kind == "plane":
        return Plane(name, pose, friction)
    if kind == "box":
        if "size" not in value:
            raise r.error(f"{key}.size", "3 positive numbers (half-extents, m)", got=False)
        size = r.vector(
            value["size"],
            f"{key}.size",
            3,
            "3 positive numbers (half-extents, m)",
            lambda v: 0 < v <= MAX_LENGTH,
        )
        x, y, z = size
        return Box(name, (x, y, z), pose, friction)
    return _mesh(r, value, key, name, pose, friction)


def _mesh(
    r: _Reader, value: dict[str, Any], key: str, name: str, pose: SE3, friction: float
) -> MeshElement:
    vertices = value.get("vertices")
    expected = f"4 to {MAX_MESH_VERTICES:,} points [x, y, z] (m) within ±{MAX_LENGTH:g}"
    if not isinstance(vertices, list) or not 4 <= len(vertices) <= MAX_MESH_VERTICES:
        raise r.error(f"{key}.vertices", expected, vertices, got=vertices is not None)
    points = [
        r.vector(v, f"{key}.vertices[{j}]", 3, "3 numbers (m)", lambda c: abs(c) <= MAX_LENGTH)
        for j, v in enumerate(vertices)
    ]
    faces = value.get("faces", [])
    if not isinstance(faces, list) or len(faces) > 2 * MAX_MESH_VERTICES:
        raise r.error(f"{key}.faces", "a list of [i, j, k] vertex indices", faces)
    rows = []
    for j, face in enumerate(faces):
        ok = isinstance(face, list) and len(face) == 3
        ok = ok and all(
            isinstance(k, int) and not isinstance(k, bool) and 0 <= k < len(points) for k in face
        )
        if not ok:
            raise r.error(
                f"{key}.faces[{j}]", f"3 vertex indices from 0 to {len(points) - 1}", face
            )
        rows.append(tuple(face))
    try:
        vertex_triples = tuple((x, y, z) for x, y, z in points)
        return MeshElement(name, vertex_triples, tuple(rows), pose, friction)
    except ConfigError as exc:  # e.g. coplanar vertices
        raise ConfigError(f"{r.path!r}: {key}: {exc}") from exc


def _context(r: _Reader, raw: dict) -> Context:
    r.keys(raw, _TOP_KEYS, "")
    if "name" not in raw:
        raise r.error("name", "the context's name (stored with its trials)", got=False)
    name = r.name(raw["name"], "name")
    if name in CONTEXT_KINDS:
        raise r.error(
            "name", "a name that is not a built-in context kind (" + ", ".join(CONTEXT_KINDS) + ")",
            name,
        )  # fmt: skip
    gravity = r.number(
        raw.get("gravity", GRAVITY), "gravity", 0.0, _MAX_GRAVITY, "m/s^2 from 0 to 100"
    )
    lift = r.number(
        raw.get("lift_height", LIFT_HEIGHT), "lift_height", 0.0, _MAX_LIFT, "m in (0, 10]"
    )
    if lift == 0:
        raise r.error("lift_height", "m in (0, 10]", raw["lift_height"])
    placement = _placement(r, raw.get("placement", "free"))
    elements = raw.get("elements", [])
    if not isinstance(elements, list) or len(elements) > MAX_ELEMENTS:
        raise r.error("elements", f"a list of up to {MAX_ELEMENTS} [[elements]] tables", elements)
    names: set[str] = set()
    built = tuple(_element(r, e, i, names) for i, e in enumerate(elements))
    return Context(name, gravity, built, placement, lift)


def read_context_file(path: str | os.PathLike[str]) -> ContextFile:
    """Read and check a TOML context file; the context, absolute path and sha256 of its bytes.

    Raises
    ------
    ConfigError
        The file cannot be read, is larger than :data:`MAX_CONTEXT_FILE_BYTES`, is not TOML, or
        a key is missing, unknown or holds a wrong value (one line naming the file and the key).
    """
    shown = str(path)
    try:
        with open(path, "rb") as f:
            data = f.read(MAX_CONTEXT_FILE_BYTES + 1)
    except OSError as exc:
        raise ConfigError(
            f"cannot read context file {shown!r}: {exc.strerror or exc}; expected a TOML file"
        ) from exc
    r = _Reader(shown)
    if len(data) > MAX_CONTEXT_FILE_BYTES:
        raise r.error(
            "(file)", f"at most {MAX_CONTEXT_FILE_BYTES:,} bytes; it is larger", got=False
        )
    try:
        raw = tomllib.loads(data.decode("utf-8"))
    except (UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise r.error("(file)", f"a UTF-8 TOML file ({exc})", got=False) from exc
    except RecursionError as exc:  # absurdly nested arrays
        raise r.error("(file)", "TOML nested less deeply", got=False) from exc
    context = _context(r, raw)
    absolute = str(Path(path).expanduser().resolve())
    return ContextFile(context, absolute, hashlib.sha256(data).hexdigest())


def load_context_file(path: str | os.PathLike[str]) -> Context:
    """The context a TOML context file describes (see :func:`read_context_file`)."""
    return read_context_file(path).context


def resolve_context(text: str, *, table_friction: float = DEFAULT_TABLE_FRICTION) -> Context:
    """The context a ``--context`` value names: a TOML context file (a path ending in
    ``.toml``) or a built-in name (:func:`~grasplens.sim.contexts.parse_context`, whose elements
    get ``table_friction``; a file gives its own frictions)."""
    if is_context_file(text):
        return load_context_file(text.strip())
    return parse_context(text, table_friction=table_friction)

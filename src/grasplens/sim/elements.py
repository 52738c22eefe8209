"""The elements of a context's environment and the object's placement, as frozen data.

:class:`Plane` (a solid half-space), :class:`Box`, :class:`MeshElement` (a convex solid) and
:class:`FittedBox` (a box placed and sized from the resting object's bounding box, resolved by
the scene builder) each carry a pose in the world frame and a sliding friction; a
:class:`Placement` says where the object starts. Each checks itself when made, naming the
element and the field. A :class:`~grasplens.sim.contexts.Context` lists them; this module builds
no MuJoCo model (see :mod:`grasplens.sim.scene`).
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable
from dataclasses import dataclass
from typing import TypeAlias

import numpy as np

from grasplens._numbers import is_number
from grasplens.errors import ConfigError
from grasplens.geometry.se3 import SE3

__all__ = [
    "DEFAULT_TABLE_FRICTION",
    "MAX_FRICTION",
    "ELEMENT_TYPES",
    "PLACEMENT_KINDS",
    "Box",
    "Element",
    "FittedBox",
    "MeshElement",
    "Placement",
    "Plane",
]

DEFAULT_TABLE_FRICTION = 0.3  # seed 001, section 6: the default friction of every element
#: The largest sliding friction coefficient a surface may have: real pairs lie between about
#: 0.04 (PTFE on steel) and 2 (soft rubber, silicone); 10 leaves room for a deliberately
#: "sticky" surface while refusing a slip of digits (MuJoCo accepts any value).
MAX_FRICTION = 10.0

#: What a :class:`FittedBox` side is measured from, on each world axis of the resting object's
#: bounding box ``[low, high]``: (low, high) -> coordinate (m).
_REFERENCES: dict[str, Callable[[float, float], float]] = {
    "low": lambda low, high: low,
    "centre": lambda low, high: (low + high) / 2,
    "high": lambda low, high: high,
    "world": lambda low, high: 0.0,
}
#: Names of environment elements: they become MuJoCo geom names.
_ELEMENT_NAME = re.compile(r"[A-Za-z][A-Za-z0-9_-]{0,63}")
#: Geom names the scene builder gives the object; an element may not take them.
_RESERVED_PREFIX = "object"


def _finite(value: object) -> float | None:
    """``value`` as a float if it is a finite real number (not a bool), else None."""
    if not is_number(value):
        return None
    number = float(value)
    return number if math.isfinite(number) else None


def _check_name(what: str, name: object) -> None:
    if not isinstance(name, str) or not _ELEMENT_NAME.fullmatch(name):
        raise ConfigError(
            f"{what} name {name!r}; expected a letter, then up to 63 letters, digits, '_' or '-'"
        )
    if name.startswith(_RESERVED_PREFIX):
        raise ConfigError(
            f"{what} name {name!r} starts with {_RESERVED_PREFIX!r}, which names the object's "
            "own geoms; choose another name"
        )


def _check_friction(label: str, friction: object) -> None:
    value = _finite(friction)
    if value is None or value < 0:
        raise ConfigError(f"{label}: friction={friction!r}; expected a number >= 0")


def _check_pose(label: str, pose: object) -> None:
    if not isinstance(pose, SE3):
        raise ConfigError(
            f"{label}: pose={pose!r}; expected an SE3 (world frame), e.g. SE3(pos=(0, 0, 0))"
        )


@dataclass(frozen=True)
class Plane:
    """A solid half-space: everything below the plane (z <= 0 of ``pose``; its +z is the
    outward normal). A table top at z = 0 is ``Plane("table")``.

    name : geom name in the scene. pose : T_world_plane. friction : sliding friction.
    """

    name: str
    pose: SE3 = SE3()
    friction: float = DEFAULT_TABLE_FRICTION

    def __post_init__(self) -> None:
        _check_name("plane", self.name)
        _check_pose(f"plane {self.name!r}", self.pose)
        _check_friction(f"plane {self.name!r}", self.friction)


@dataclass(frozen=True)
class Box:
    """A solid box. half_extents : (3,) float, m, along the box's own axes. pose : T_world_box
    (its centre and axes). friction : sliding friction."""

    name: str
    half_extents: tuple[float, float, float]
    pose: SE3 = SE3()
    friction: float = DEFAULT_TABLE_FRICTION

    def __post_init__(self) -> None:
        _check_name("box", self.name)
        label = f"box {self.name!r}"
        half = tuple(self.half_extents) if isinstance(self.half_extents, tuple | list) else None
        if (
            half is None
            or len(half) != 3
            or not all(is_number(h) and math.isfinite(h) and h > 0 for h in half)
        ):
            raise ConfigError(
                f"{label}: half_extents={self.half_extents!r}; expected 3 positive numbers (m)"
            )
        object.__setattr__(self, "half_extents", tuple(float(h) for h in half))
        _check_pose(label, self.pose)
        _check_friction(label, self.friction)


@dataclass(frozen=True)
class MeshElement:
    """A solid convex mesh (MuJoCo collides a mesh as its convex hull).

    vertices : (v, 3) float as a tuple of triples, m, element frame; at least 4, not coplanar.
    faces : (f, 3) int as a tuple of triples, indices into ``vertices``; empty: MuJoCo uses the
        convex hull. pose : T_world_element. friction : sliding friction.
    """

    name: str
    vertices: tuple[tuple[float, float, float], ...]
    faces: tuple[tuple[int, int, int], ...] = ()
    pose: SE3 = SE3()
    friction: float = DEFAULT_TABLE_FRICTION

    def __post_init__(self) -> None:
        _check_name("mesh", self.name)
        label = f"mesh {self.name!r}"
        try:
            verts = np.asarray(self.vertices, dtype=float)
        except (TypeError, ValueError):
            verts = np.zeros((0, 0))
        if verts.ndim != 2 or verts.shape[1] != 3 or len(verts) < 4:
            raise ConfigError(
                f"{label}: vertices has shape {verts.shape}; expected (v, 3) with v >= 4 (m)"
            )
        if not np.all(np.isfinite(verts)):
            raise ConfigError(f"{label}: vertices hold NaN or infinite values; expected numbers")
        centred = verts - verts.mean(axis=0)
        if np.linalg.matrix_rank(centred, tol=1e-9 * max(1.0, float(np.abs(centred).max()))) < 3:
            raise ConfigError(f"{label}: vertices are coplanar; expected a solid (3D) point set")
        try:
            faces = np.asarray(self.faces, dtype=float).reshape(len(self.faces), -1)
        except (TypeError, ValueError):
            faces = np.zeros((0, 0))
        if len(self.faces) and (faces.shape[1] != 3 or np.any(faces != np.round(faces))):
            raise ConfigError(
                f"{label}: faces has shape {faces.shape}; expected (f, 3) vertex indices"
            )
        if len(self.faces) and (faces.min() < 0 or faces.max() >= len(verts)):
            raise ConfigError(
                f"{label}: a face index is outside 0 .. {len(verts) - 1}; expected indices "
                "of the vertices"
            )
        object.__setattr__(self, "vertices", tuple(tuple(map(float, v)) for v in verts))
        object.__setattr__(self, "faces", tuple(tuple(int(i) for i in f) for f in faces))
        _check_pose(label, self.pose)
        _check_friction(label, self.friction)


Side: TypeAlias = tuple[str, float]


@dataclass(frozen=True)
class FittedBox:
    """An axis-aligned box placed and sized from the resting object's world bounding box.

    The scene builder turns it into a :class:`Box` once it knows where the object rests
    (:meth:`resolve`), so a bin's walls or a shelf's board follow any object's footprint.

    x, y, z : for each world axis, the box's (low side, high side); each side is
        ``(reference, offset)``: reference ``"low"``, ``"centre"`` or ``"high"`` of the object's
        bounding box on that axis, or ``"world"`` (0); offset in m added to it.
    """

    name: str
    x: tuple[Side, Side]
    y: tuple[Side, Side]
    z: tuple[Side, Side]
    friction: float = DEFAULT_TABLE_FRICTION

    def __post_init__(self) -> None:
        _check_name("fitted box", self.name)
        label = f"fitted box {self.name!r}"
        for axis in "xyz":
            sides = getattr(self, axis)
            ok = isinstance(sides, tuple) and len(sides) == 2
            ok = ok and all(
                isinstance(s, tuple)
                and len(s) == 2
                and s[0] in _REFERENCES
                and is_number(s[1])
                and math.isfinite(s[1])
                for s in sides
            )
            if not ok:
                raise ConfigError(
                    f"{label}: {axis}={sides!r}; expected two sides (reference, offset m) with "
                    f"reference one of {', '.join(_REFERENCES)}"
                )
        _check_friction(label, self.friction)

    def resolve(self, bounds_world: np.ndarray) -> Box:
        """The box around an object whose world bounding box is ``bounds_world``.

        bounds_world : (2, 3) float, m, world frame: the lowest and highest corner.
        """
        low, high = np.asarray(bounds_world, dtype=float)
        sides = np.array(
            [
                [_REFERENCES[ref](low[i], high[i]) + offset for ref, offset in getattr(self, a)]
                for i, a in enumerate("xyz")
            ]
        )  # (3, 2): per axis, the low and the high side
        half = (sides[:, 1] - sides[:, 0]) / 2
        if not np.all(half > 0):
            raise ConfigError(
                f"fitted box {self.name!r}: its sides {sides.tolist()} m give half extents "
                f"{half.tolist()}; expected each high side above its low side"
            )
        centre = sides.mean(axis=1)
        return Box(self.name, tuple(half.tolist()), SE3(pos=tuple(centre.tolist())), self.friction)


Element: TypeAlias = Plane | Box | MeshElement | FittedBox
#: The classes a context's ``elements`` may hold.
ELEMENT_TYPES = (Plane, Box, MeshElement, FittedBox)

#: How a :class:`Placement` puts the object in the scene.
PLACEMENT_KINDS = ("free", "stable_pose", "pose")


@dataclass(frozen=True)
class Placement:
    """Where the object starts.

    kind : ``"free"`` (the object frame is the world frame), ``"stable_pose"`` (resting in its
        stable pose ``stable_pose`` — 0 is the most probable — with its lowest point on a support
        whose top is at z = ``support_height``, m) or ``"pose"`` (T_world_obj = ``pose``).
    """

    kind: str = "free"
    stable_pose: int | None = None
    support_height: float = 0.0
    pose: SE3 | None = None

    def __post_init__(self) -> None:
        if self.kind not in PLACEMENT_KINDS:
            raise ConfigError(
                f"placement kind {self.kind!r}; expected one of {', '.join(PLACEMENT_KINDS)}"
            )
        resting = self.kind == "stable_pose"
        index = self.stable_pose
        number = _finite(index)
        if resting and (number is None or number != int(number) or number < 0):
            raise ConfigError(
                f"placement 'stable_pose': stable_pose={index!r}; expected an index >= 0 "
                "(0 = most probable resting pose)"
            )
        if not resting and index is not None:
            raise ConfigError(
                f"placement {self.kind!r}: stable_pose={index!r}; expected None (only a "
                "'stable_pose' placement takes an index)"
            )
        if resting and number is not None:
            object.__setattr__(self, "stable_pose", int(number))
        height = self.support_height
        if not (is_number(height) and math.isfinite(height)):
            raise ConfigError(
                f"placement {self.kind!r}: support_height={height!r}; expected a number (m)"
            )
        if not resting and height != 0:
            raise ConfigError(
                f"placement {self.kind!r}: support_height={height!r}; expected 0 (a support "
                "height belongs to a 'stable_pose' placement)"
            )
        if (self.kind == "pose") != isinstance(self.pose, SE3):
            raise ConfigError(
                f"placement {self.kind!r}: pose={self.pose!r}; expected "
                + ("an SE3 T_world_obj" if self.kind == "pose" else "None")
            )

    @classmethod
    def free(cls) -> Placement:
        """The object at the world origin, in its own frame's orientation."""
        return cls()

    @classmethod
    def resting(cls, stable_pose: int, support_height: float = 0.0) -> Placement:
        """The object in stable pose ``stable_pose`` on a support whose top is at z (m)."""
        return cls("stable_pose", stable_pose=stable_pose, support_height=support_height)

    @classmethod
    def at(cls, pose: SE3) -> Placement:
        """The object at T_world_obj = ``pose``."""
        return cls("pose", pose=pose)

    def describe(self) -> str:
        """One line for people: ``"in stable pose 0 on a support at z = 0 m"``."""
        if self.kind == "stable_pose":
            return (
                f"in stable pose {self.stable_pose} on a support at z = {self.support_height:g} m"
            )
        if self.kind == "pose":
            pos = ", ".join(f"{v:g}" for v in self.pose.pos)  # type: ignore[union-attr]
            quat = ", ".join(f"{v:.4g}" for v in self.pose.quat)  # type: ignore[union-attr]
            return f"at position ({pos}) m, quaternion ({quat})"
        return "free at the world origin"

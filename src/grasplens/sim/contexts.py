"""Simulation contexts: the world a grasp is tried in, as data the scene builder reads.

A :class:`Context` lists its environment: gravity, the elements around the object (half-space
:class:`Plane`, :class:`Box`, convex :class:`MeshElement`, and :class:`FittedBox`, a box placed
and sized from the resting object's bounding box; :mod:`grasplens.sim.elements`) and the
object's :class:`Placement` (free at its own origin, in stable pose K on a support, or at an
explicit pose). The built-in kinds of the CLI's names (``free_float``, ``table:K``, ``bin:K``,
``shelf:K``) are one function of data each, registered in :data:`CONTEXT_KINDS`; users build a
``Context`` directly or write a TOML context file (:mod:`grasplens.sim.context_files`). This
module builds no MuJoCo model (see :mod:`grasplens.sim.scene`).
"""

from __future__ import annotations

import re
from collections.abc import Callable
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from grasplens._numbers import is_number
from grasplens.errors import ConfigError
from grasplens.sim.elements import (
    DEFAULT_TABLE_FRICTION,
    ELEMENT_TYPES,
    MAX_FRICTION,
    PLACEMENT_KINDS,
    Box,
    Element,
    FittedBox,
    MeshElement,
    Placement,
    Plane,
)

__all__ = [
    "BIN_CLEARANCE",
    "BIN_WALL_HEIGHT",
    "BIN_WALL_THICKNESS",
    "CONTEXT_KINDS",
    "DEFAULT_TABLE_FRICTION",
    "ELEMENT_TYPES",
    "GRAVITY",
    "LIFT_HEIGHT",
    "MAX_FRICTION",
    "PLACEMENT_KINDS",
    "SHELF_BOARD_THICKNESS",
    "SHELF_CLEARANCE",
    "SHELF_LIFT_HEIGHT",
    "SHELF_OVERHANG",
    "Box",
    "Context",
    "ContextKind",
    "Element",
    "FittedBox",
    "MeshElement",
    "Placement",
    "Plane",
    "canonical_context_name",
    "is_context_file",
    "parse_context",
]

LIFT_HEIGHT = 0.10  # m, seed 001 section 5.4
GRAVITY = 9.81  # m/s^2

#: bin:K — gap between the resting object's bounding box and the inner face of each wall (m).
BIN_CLEARANCE = 0.03
#: bin:K — height of the walls above the floor (m).
BIN_WALL_HEIGHT = 0.08
#: bin:K — thickness of each wall (m).
BIN_WALL_THICKNESS = 0.01
#: shelf:K — gap between the resting object's top and the underside of the board above it (m).
SHELF_CLEARANCE = 0.05
#: shelf:K — thickness of the board above the object (m).
SHELF_BOARD_THICKNESS = 0.02
#: shelf:K — how far the board reaches beyond the object's footprint on every side (m).
SHELF_OVERHANG = 0.30
#: shelf:K — the lift (m): less than the clearance, as a shelf pick raises the object just off
#: its board before pulling it out (a 10 cm lift would press every grasp into the board).
SHELF_LIFT_HEIGHT = 0.02


@dataclass(frozen=True)
class Context:
    """Where a grasp is tried: gravity, the elements around the object and its placement.

    name : the name its trials are stored under.
    gravity : magnitude along world -z (m/s^2); 0 for free floating.
    elements : the environment (:class:`Plane`, :class:`Box`, :class:`MeshElement`,
        :class:`FittedBox`), added to the scene in this order; names distinct.
    placement : how the object is put in the scene (:class:`Placement`).
    lift_height : how far the gripper moves along world +z after closing (m).
    """

    name: str
    gravity: float = 0.0
    elements: tuple[Element, ...] = ()
    placement: Placement = Placement()
    lift_height: float = LIFT_HEIGHT

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name or self.name != self.name.strip():
            raise ConfigError(
                f"context name {self.name!r}; expected a non-empty name without spaces around it"
            )
        label = f"context {self.name!r}"
        if not (is_number(self.gravity) and np.isfinite(self.gravity) and self.gravity >= 0):
            raise ConfigError(f"{label}: gravity={self.gravity}; expected >= 0")
        if not (
            is_number(self.lift_height) and np.isfinite(self.lift_height) and self.lift_height > 0
        ):
            raise ConfigError(
                f"{label}: lift_height={self.lift_height} m; expected a positive distance"
            )
        if not isinstance(self.elements, tuple | list):
            raise ConfigError(
                f"{label}: elements={self.elements!r}; expected a tuple of Plane, Box, "
                "MeshElement or FittedBox"
            )
        object.__setattr__(self, "elements", tuple(self.elements))
        names: set[str] = set()
        for i, element in enumerate(self.elements):
            if not isinstance(element, ELEMENT_TYPES):
                raise ConfigError(
                    f"{label}: elements[{i}] is {element!r}; expected a Plane, Box, MeshElement "
                    "or FittedBox"
                )
            if element.name in names:
                raise ConfigError(
                    f"{label}: elements[{i}] is named {element.name!r} like an earlier one; "
                    "give each element its own name"
                )
            names.add(element.name)
        if not isinstance(self.placement, Placement):
            raise ConfigError(
                f"{label}: placement={self.placement!r}; expected a Placement, e.g. "
                "Placement.resting(0)"
            )

    @property
    def fitted(self) -> bool:
        """Whether an element is placed from the object's bounding box (:class:`FittedBox`)."""
        return any(isinstance(e, FittedBox) for e in self.elements)

    def resolve_elements(
        self, bounds_world: np.ndarray | None = None
    ) -> tuple[Plane | Box | MeshElement, ...]:
        """The elements with every :class:`FittedBox` made a :class:`Box`.

        bounds_world : (2, 3) float, m: the resting object's world bounding box; needed only
            when the context has fitted elements.
        """
        if self.fitted and bounds_world is None:
            raise ConfigError(
                f"context {self.name!r} fits elements around the object; expected the object's "
                "world bounding box (bounds_world)"
            )
        return tuple(
            e.resolve(bounds_world) if isinstance(e, FittedBox) else e  # type: ignore[arg-type]
            for e in self.elements
        )

    def describe(self) -> str:
        """One line for people: gravity, placement, elements."""
        parts = [f"gravity {self.gravity:g} m/s²", f"object {self.placement.describe()}"]
        kinds = {Plane: "plane", Box: "box", MeshElement: "mesh", FittedBox: "box"}
        for e in self.elements:
            text = f"{kinds[type(e)]} {e.name!r}"
            if isinstance(e, Box):
                text += " " + " × ".join(f"{2 * h:g}" for h in e.half_extents) + " m"
            elif isinstance(e, FittedBox):
                text += " fitted around the object"
            text += f" (friction {e.friction:g})"
            parts.append(text)
        parts.append(f"lift {self.lift_height:g} m")
        return "; ".join(parts)


# --- built-in kinds: one function of data each -------------------------------------------------


def _stable_pose_index(kind: str, arg: str | None) -> int:
    # ASCII digits only: int() would also read other scripts' digits ('table:٠' as table:0).
    if arg is None or not re.fullmatch(r"[0-9]+", arg):
        shown = kind if arg is None else f"{kind}:{arg}"
        raise ConfigError(
            f"context {shown!r} needs a stable-pose index; expected e.g. '{kind}:0' "
            "(0 = most probable resting pose)"
        )
    return int(arg)


def _free_float(arg: str | None, friction: float) -> Context:
    """No gravity, no obstacles: the object floats at its own origin."""
    if arg is not None:
        raise ConfigError(f"context 'free_float:{arg}' takes no argument; write 'free_float'")
    return Context("free_float")


def _table(arg: str | None, friction: float) -> Context:
    """On a table top at z = 0 in stable pose K, under gravity."""
    k = _stable_pose_index("table", arg)
    return Context(
        f"table:{k}",
        gravity=GRAVITY,
        elements=(Plane("table", friction=friction),),
        placement=Placement.resting(k),
    )


def _bin(arg: str | None, friction: float) -> Context:
    """In stable pose K on the floor of an open box: four walls BIN_CLEARANCE from the object's
    footprint, BIN_WALL_HEIGHT high, BIN_WALL_THICKNESS thick (what bin picking sees)."""
    k = _stable_pose_index("bin", arg)
    c, t, height = BIN_CLEARANCE, BIN_WALL_THICKNESS, BIN_WALL_HEIGHT
    z = (("low", 0.0), ("low", height))  # from the floor (the resting object's lowest point)
    outer = (("low", -c - t), ("high", c + t))
    inner = (("low", -c), ("high", c))
    walls = (
        FittedBox("wall_x_low", x=(("low", -c - t), ("low", -c)), y=outer, z=z, friction=friction),
        FittedBox("wall_x_high", x=(("high", c), ("high", c + t)), y=outer, z=z, friction=friction),
        FittedBox("wall_y_low", x=inner, y=(("low", -c - t), ("low", -c)), z=z, friction=friction),
        FittedBox("wall_y_high", x=inner, y=(("high", c), ("high", c + t)), z=z, friction=friction),
    )
    return Context(
        f"bin:{k}",
        gravity=GRAVITY,
        elements=(Plane("floor", friction=friction), *walls),
        placement=Placement.resting(k),
    )


def _shelf(arg: str | None, friction: float) -> Context:
    """In stable pose K on a shelf, with the next board SHELF_CLEARANCE above the object's top
    (so approaches from above collide); lifted SHELF_LIFT_HEIGHT."""
    k = _stable_pose_index("shelf", arg)
    reach = (("low", -SHELF_OVERHANG), ("high", SHELF_OVERHANG))
    board = FittedBox(
        "board",
        x=reach,
        y=reach,
        z=(("high", SHELF_CLEARANCE), ("high", SHELF_CLEARANCE + SHELF_BOARD_THICKNESS)),
        friction=friction,
    )
    return Context(
        f"shelf:{k}",
        gravity=GRAVITY,
        elements=(Plane("shelf", friction=friction), board),
        placement=Placement.resting(k),
        lift_height=SHELF_LIFT_HEIGHT,
    )


class ContextKind(NamedTuple):
    """A built-in kind of context: ``build(argument or None, friction)``, how to write it."""

    build: Callable[[str | None, float], Context]
    syntax: str
    summary: str


#: The built-in kinds by the name before ':' (``table:0`` is kind ``table``, argument ``0``).
#: A new kind is one function of data added here.
CONTEXT_KINDS: dict[str, ContextKind] = {
    "free_float": ContextKind(_free_float, "free_float", "no gravity, no obstacles"),
    "table": ContextKind(_table, "table:K", "on a table in stable pose K"),
    "bin": ContextKind(_bin, "bin:K", "in stable pose K inside an open box"),
    "shelf": ContextKind(_shelf, "shelf:K", "in stable pose K with a board above"),
}


def is_context_file(text: object) -> bool:
    """Whether a ``--context`` value names a TOML context file (it ends in ``.toml``)."""
    return isinstance(text, str) and text.strip().lower().endswith(".toml")


def parse_context(text: str, *, table_friction: float = DEFAULT_TABLE_FRICTION) -> Context:
    """A built-in context from its name: ``free_float``, ``table:K``, ``bin:K``, ``shelf:K``.

    table_friction : the friction of every element of the context.
    The returned context's ``name`` is canonical (``' table:00'`` gives ``table:0``): that is the
    name stored in a database and the one to look trials up by. A ``--context`` value that may
    also be a TOML context file goes to :func:`grasplens.sim.context_files.resolve_context`.
    """
    if not isinstance(text, str):
        raise ConfigError(
            f"context {text!r} is not a name; expected e.g. 'free_float' or 'table:0'"
        )
    if is_context_file(text):
        raise ConfigError(
            f"context {text!r} is a context file, not a name; read it with "
            "grasplens.sim.context_files.resolve_context (RunConfig and --context do)"
        )
    kind, colon, arg = text.strip().partition(":")
    if kind not in CONTEXT_KINDS:
        choices = ", ".join(k.syntax for k in CONTEXT_KINDS.values())
        raise ConfigError(
            f"unknown context {text!r}; expected one of: {choices} (K = stable pose), or a "
            "context file ending in .toml"
        )
    return CONTEXT_KINDS[kind].build(arg if colon else None, table_friction)


def canonical_context_name(text: str) -> str:
    """The name under which trials of context ``text`` are stored (``'table:00'`` → ``'table:0'``).

    Raises ConfigError for a name that is not a context (see :func:`parse_context`).
    """
    return parse_context(text).name

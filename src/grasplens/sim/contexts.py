"""Simulation contexts: the world a grasp is tried in (free-floating, on a table in a stable pose).

A context is data, not code: a frozen dataclass that the scene builder reads. Users add their own
by constructing ``Context`` directly. Parsing of the CLI's names (``free_float``, ``table:K``)
lives here too.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np

from grasplens.errors import ConfigError

__all__ = [
    "Context",
    "canonical_context_name",
    "parse_context",
    "CONTEXT_KINDS",
    "DEFAULT_TABLE_FRICTION",
    "LIFT_HEIGHT",
]

DEFAULT_TABLE_FRICTION = 0.3  # seed 001, section 6
LIFT_HEIGHT = 0.10  # m, seed 001 section 5.4
GRAVITY = 9.81  # m/s^2


@dataclass(frozen=True)
class Context:
    """Where a grasp is tried.

    gravity : magnitude along world -z (m/s^2); 0 for free floating.
    table : whether a table top occupies z <= 0.
    stable_pose : index of the object's resting pose on the table (0 = most probable), or None
        for an object left at its own frame's origin.
    table_friction : sliding friction between object and table.
    lift_height : how far the gripper moves along world +z after closing (m).
    """

    name: str
    gravity: float = 0.0
    table: bool = False
    stable_pose: int | None = None
    table_friction: float = DEFAULT_TABLE_FRICTION
    lift_height: float = LIFT_HEIGHT

    def __post_init__(self) -> None:
        if not (np.isfinite(self.gravity) and self.gravity >= 0):
            raise ConfigError(f"context {self.name!r}: gravity={self.gravity}; expected >= 0")
        if not (np.isfinite(self.table_friction) and self.table_friction >= 0):
            raise ConfigError(
                f"context {self.name!r}: table friction {self.table_friction}; expected >= 0"
            )
        if not (np.isfinite(self.lift_height) and self.lift_height > 0):
            raise ConfigError(
                f"context {self.name!r}: lift_height={self.lift_height} m; expected a positive "
                "distance"
            )
        if self.table and self.stable_pose is None:
            raise ConfigError(f"context {self.name!r}: a table context needs a stable pose index")


def _free_float(arg: str | None, table_friction: float) -> Context:
    if arg is not None:
        raise ConfigError(f"context 'free_float:{arg}' takes no argument; write 'free_float'")
    return Context("free_float")


def _table(arg: str | None, table_friction: float) -> Context:
    # ASCII digits only: int() would also read other scripts' digits ('table:٠' as table:0).
    if arg is None or not re.fullmatch(r"[0-9]+", arg):
        shown = "table" if arg is None else f"table:{arg}"
        raise ConfigError(
            f"context {shown!r} needs a stable-pose index; expected e.g. 'table:0' "
            "(0 = most probable resting pose)"
        )
    return Context(
        f"table:{int(arg)}",
        gravity=GRAVITY,
        table=True,
        stable_pose=int(arg),
        table_friction=table_friction,
    )


CONTEXT_KINDS = {"free_float": _free_float, "table": _table}


def parse_context(text: str, *, table_friction: float = DEFAULT_TABLE_FRICTION) -> Context:
    """A context from its name: ``free_float`` or ``table:K``.

    The returned context's ``name`` is canonical (``' table:00'`` gives ``table:0``): that is the
    name stored in a database and the one to look trials up by.
    """
    if not isinstance(text, str):
        raise ConfigError(
            f"context {text!r} is not a name; expected e.g. 'free_float' or 'table:0'"
        )
    kind, _, arg = text.strip().partition(":")
    if kind not in CONTEXT_KINDS:
        raise ConfigError(
            f"unknown context {text!r}; expected one of: free_float, table:K (K = stable pose)"
        )
    return CONTEXT_KINDS[kind](arg if _ else None, table_friction)


def canonical_context_name(text: str) -> str:
    """The name under which trials of context ``text`` are stored (``'table:00'`` → ``'table:0'``).

    Raises ConfigError for a name that is not a context (see :func:`parse_context`).
    """
    return parse_context(text).name

"""The TOML adapter of a user's gripper model: its format, reading it, and checking its values.

The adapter says what grasplens cannot guess from a model: where the TCP is, which bodies are
fingers, and which actuator commands open and close the hand in each preshape. This module
reads the file, checks its keys and values with errors that name the file, and turns the
settings that change the model before it is compiled (the TCP, added servos) into
:class:`~grasplens.grippers.mjcf_prepare.SpecSettings`; the names that need the compiled model
(fingers, actuators, joints, preshapes) are resolved in :mod:`grasplens.grippers.mjcf_resolve`.

Adapter format (``my_gripper.toml`` beside ``my_gripper.xml`` unless given explicitly)::

    name = "my_gripper"          # optional; default: the model file's stem
    tcp_site = "tcp"             # a site of the model: its frame is the TCP (+z approach)
    fingers = ["left_finger", "right_finger"]  # bodies; a finger is the body and its subtree
    opening_joints = ["left_slide", "right_slide"]  # optional, see below
    opening_offset = 0.0         # optional, metres

    [preshapes.default]          # one table per preshape, the first is the default
    open = { left_act = 0.0, right_act = 0.0 }      # actuator -> ctrl of the open hand (*)
    close = { left_act = 0.04, right_act = 0.04 }   # actuator -> ctrl closing it
    qpos = { left_slide = 0.0 }  # optional: joint -> initial position of the open preshape

(*) The open ctrl is not applied during a trial (the hand starts at its open joint positions
and is driven by ``close``); it gives those positions through the position servos, see Rules.

A model without a site (URDF has none) gives the TCP as a pose in one of its bodies instead of
``tcp_site``; a model without actuators (URDF again) lets the adapter add position servos::

    [tcp]
    body = "palm"
    pos = [0.0, 0.0, 0.1]        # m, in the body frame
    quat = [1.0, 0.0, 0.0, 0.0]  # wxyz, optional

    [actuators.left_act]
    joint = "left_slide"
    kp = 2000.0                  # N/m (or N m/rad)
    kv = 0.0                     # optional damping, N s/m
    forcerange = [-30.0, 30.0]   # optional force limit, N
    ctrlrange = [0.0, 0.04]      # optional

Rules. The actuators a preshape drives are the keys of the first preshape's ``close`` table, in
that order; every ``open`` and ``close`` table names exactly those (other actuators of the model
stay at ctrl 0). The gripper's joints are the joints those actuators drive plus every joint of
the finger subtrees; their open positions come from ``qpos``, else from the open ctrl of a
position actuator on that joint, else from the model's ``qpos0``. The TCP frame is read at
``qpos0``, so put the site on the palm, not on a moving finger.

``opening`` is the scalar grasplens records as ``finger_opening`` (it never decides an
outcome): ``opening_offset + sum(w_j * q_j)`` over ``opening_joints``, a list (every ``w_j`` = 1)
or a table ``{joint = w_j}``. For slides that close towards each other from an opening of 8 cm,
``opening_offset = 0.08`` and ``opening_joints = {left = -1.0, right = -1.0}`` give the distance
between the pads. Without ``opening_joints`` it is NaN.
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import mujoco

from grasplens.errors import GripperError
from grasplens.geometry.se3 import SE3
from grasplens.grippers.mjcf_prepare import AddedActuator, SpecSettings

__all__ = [
    "EXAMPLE",
    "EXAMPLE_LINE",
    "MAX_OPENING",
    "MAX_OPENING_WEIGHT",
    "MAX_TCP_DISTANCE",
    "PRESHAPE_KEYS",
    "Adapter",
    "listing",
    "load_adapter",
    "spec_settings",
]

_ADAPTER_KEYS = (
    "name",
    "tcp_site",
    "tcp",
    "fingers",
    "opening_joints",
    "opening_offset",
    "actuators",
    "preshapes",
)
PRESHAPE_KEYS = ("open", "close", "qpos")
_ACTUATOR_KEYS = ("joint", "kp", "kv", "forcerange", "ctrlrange")
_TCP_KEYS = ("body", "pos", "quat")
EXAMPLE = """\
    tcp_site = "tcp"
    fingers = ["left_finger", "right_finger"]

    [preshapes.default]
    open = { left_act = 0.0, right_act = 0.0 }
    close = { left_act = 0.04, right_act = 0.04 }"""
#: :data:`EXAMPLE` told in one line, for an error message (which is one line).
EXAMPLE_LINE = (
    'e.g. tcp_site = "tcp", fingers = ["left_finger", "right_finger"] and a '
    "[preshapes.default] table with open = { left_act = 0.0, right_act = 0.0 } and "
    'close = { left_act = 0.04, right_act = 0.04 } (README, "User grippers", has the format)'
)
#: m: how far the TCP may lie from the body that carries it, and the largest opening_offset;
#: the widest parallel grippers open about 0.3 m, so 1 m is a slip of units, not a hand.
MAX_TCP_DISTANCE = 1.0
MAX_OPENING = 1.0
#: The largest |weight| of an opening joint (m per m or per rad): a finger 1 m long moves its
#: tip 1 m per rad, so 10 is no gripper's.
MAX_OPENING_WEIGHT = 10.0


def listing(names: Iterable[str | None]) -> str:
    """The non-empty names, sorted and comma-separated, or ``(none)``."""
    present = sorted(n for n in names if n)
    return ", ".join(present) if present else "(none)"


def _finite(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)


def _plural(kind: str) -> str:
    return kind[:-1] + "ies" if kind.endswith("y") else kind + "s"


class Adapter:
    """The adapter's table (``raw``), with checks whose errors name its file.

    path : the adapter file; model : the model file it adapts (named when a name is unknown).
    """

    def __init__(self, path: Path, model: Path, raw: dict) -> None:
        self.path, self.model, self.raw = path, model, raw

    def error(self, message: str) -> GripperError:
        return GripperError(f"gripper adapter {str(self.path)!r}: {message}")

    def check_keys(self, table: dict, allowed: tuple[str, ...], where: str) -> None:
        unknown = [k for k in table if k not in allowed]
        if unknown:
            raise self.error(
                f"unknown key {unknown[0]!r} in {where}; expected one of {', '.join(allowed)}"
            )

    def number(self, value: Any, where: str) -> float:
        if not _finite(value):
            raise self.error(f"{where} = {value!r}; expected a finite number")
        return float(value)

    def vector(self, value: Any, n: int, where: str) -> tuple[float, ...]:
        if not isinstance(value, list) or len(value) != n:
            raise self.error(f"{where} = {value!r}; expected a list of {n} numbers")
        for v in value:
            if not _finite(v):
                raise self.error(f"{where} = {value!r}; expected a list of {n} finite numbers")
        return tuple(float(v) for v in value)

    def bounded(self, value: Any, where: str, low: float, high: float, what: str) -> float:
        """A finite number from ``low`` to ``high``, described as ``what`` when it is not."""
        number = self.number(value, where)
        if not low <= number <= high:
            raise self.error(f"{where} = {value!r}; expected {what}")
        return number

    def span(self, value: Any, where: str) -> tuple[float, float]:
        """Two numbers ``[low, high]`` with low < high."""
        low, high = self.vector(value, 2, where)
        if not low < high:
            raise self.error(f"{where} = {value!r}; expected [low, high] with low < high")
        return low, high

    def names(self, value: Any, where: str) -> list[str]:
        if not isinstance(value, list) or not value or not all(isinstance(v, str) for v in value):
            raise self.error(f"{where} = {value!r}; expected a non-empty list of names")
        return value

    def table(self, value: Any, where: str) -> dict:
        if not isinstance(value, dict):
            raise self.error(f"{where} = {value!r}; expected a table")
        return value

    def unknown(self, kind: str, name: Any, available: Iterable[str], where: str) -> GripperError:
        return self.error(
            f"{where} names {kind} {name!r}, which model {str(self.model)!r} lacks; "
            f"its {_plural(kind)} are: {listing(available)}"
        )


def load_adapter(path: Path, model: Path) -> Adapter:
    """Read the adapter file of ``model`` and check its top-level keys.

    Raises
    ------
    GripperError
        The file cannot be read, is not UTF-8 TOML, or has a key the format does not know.
    """
    try:
        raw = tomllib.loads(path.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as exc:  # its message gives the line and column
        raise GripperError(f"gripper adapter {str(path)!r} is not valid TOML: {exc}") from exc
    except (OSError, UnicodeDecodeError) as exc:
        raise GripperError(
            f"cannot read gripper adapter {str(path)!r}: {exc}; expected a UTF-8 TOML file"
        ) from exc
    adapter = Adapter(path, model, raw)
    adapter.check_keys(raw, _ADAPTER_KEYS, "the adapter")
    return adapter


def spec_settings(adapter: Adapter, spec: mujoco.MjSpec) -> SpecSettings:
    """The TCP (``tcp_site`` or ``[tcp]``) and the added servos (``[actuators]``), checked
    against the names of the loaded, not yet compiled model."""
    tcp_site, tcp_body, tcp_pose = _tcp(adapter, spec)
    return SpecSettings(tcp_site, tcp_body, tcp_pose, _added_actuators(adapter, spec))


def _tcp(adapter: Adapter, spec: mujoco.MjSpec) -> tuple[str | None, str | None, SE3 | None]:
    """(tcp_site, tcp_body, T_body_tcp): a site of the model, or a pose in one of its bodies."""
    raw = adapter.raw
    if ("tcp_site" in raw) == ("tcp" in raw):
        raise adapter.error(
            'expected exactly one of tcp_site = "<site>" or a [tcp] table '
            f"(body, pos, quat); its sites are: {listing(s.name for s in spec.sites)}"
        )
    tcp_site = raw.get("tcp_site")
    if tcp_site is not None:
        if not isinstance(tcp_site, str):
            raise adapter.error(f"tcp_site = {tcp_site!r}; expected a site name")
        sites = {s.name for s in spec.sites}
        if tcp_site not in sites:
            raise adapter.unknown("site", tcp_site, sites, "tcp_site")
        return tcp_site, None, None
    spec_bodies = {b.name for b in spec.bodies if b.name}
    tcp = adapter.table(raw["tcp"], "[tcp]")
    adapter.check_keys(tcp, _TCP_KEYS, "[tcp]")
    if "body" not in tcp:
        raise adapter.error(f"[tcp] lacks body; its bodies are: {listing(spec_bodies)}")
    tcp_body = tcp["body"]
    if not isinstance(tcp_body, str) or tcp_body not in spec_bodies:
        raise adapter.unknown("body", tcp_body, spec_bodies, "[tcp] body")
    pos = tcp.get("pos", [0.0, 0.0, 0.0])
    x, y, z = adapter.vector(pos, 3, "[tcp] pos")
    if math.hypot(x, y, z) > MAX_TCP_DISTANCE:
        raise adapter.error(
            f"[tcp] pos = {pos!r}; expected a point within {MAX_TCP_DISTANCE:g} m of body "
            f"{tcp_body!r} (metres, in the body's frame)"
        )
    quat = tcp.get("quat", [1.0, 0.0, 0.0, 0.0])
    qw, qx, qy, qz = adapter.vector(quat, 4, "[tcp] quat")
    if not any((qw, qx, qy, qz)):
        raise adapter.error(
            f"[tcp] quat = {quat!r}; expected a rotation w, x, y, z, not all 0 "
            "(e.g. [1.0, 0.0, 0.0, 0.0], no rotation)"
        )
    return None, tcp_body, SE3((x, y, z), (qw, qx, qy, qz))


def _added_actuators(adapter: Adapter, spec: mujoco.MjSpec) -> tuple[AddedActuator, ...]:
    """The ``[actuators.NAME]`` tables, in their order."""
    spec_joints = {j.name for j in spec.joints if j.name}
    existing = {act.name for act in spec.actuators}
    table = adapter.table(adapter.raw.get("actuators", {}), "[actuators]")
    return tuple(
        _added_actuator(adapter, name, entry, spec_joints, existing)
        for name, entry in table.items()
    )


def _added_actuator(
    adapter: Adapter, name: str, entry: Any, spec_joints: set[str], existing: set[str]
) -> AddedActuator:
    where = f"[actuators.{name}]"
    entry = adapter.table(entry, where)
    adapter.check_keys(entry, _ACTUATOR_KEYS, where)
    if name in existing:
        raise adapter.error(
            f"{where}: the model already has an actuator {name!r}; give the added one another name"
        )
    for key in ("joint", "kp"):
        if key not in entry:
            raise adapter.error(f'{where} lacks {key}; expected joint = "<joint>" and kp = <gain>')
    if not isinstance(entry["joint"], str) or entry["joint"] not in spec_joints:
        raise adapter.unknown("joint", entry["joint"], spec_joints, f"{where} joint")
    kp = adapter.number(entry["kp"], f"{where} kp")
    if kp <= 0:
        raise adapter.error(f"{where} kp = {entry['kp']!r}; expected a gain > 0 (N/m or N m/rad)")
    return AddedActuator(
        name=name,
        joint=entry["joint"],
        kp=kp,
        kv=adapter.bounded(
            entry.get("kv", 0.0),
            f"{where} kv",
            0.0,
            math.inf,
            "a damping >= 0 (N s/m or N m s/rad)",
        ),  # fmt: skip
        forcerange=_optional_range(adapter, entry, "forcerange", where),
        ctrlrange=_optional_range(adapter, entry, "ctrlrange", where),
    )


def _optional_range(
    adapter: Adapter, entry: dict, key: str, where: str
) -> tuple[float, float] | None:
    if key not in entry:
        return None
    return adapter.span(entry[key], f"{where} {key}")

"""The interface every gripper implements: how to build it, its preshapes, how to open and close it.

A gripper is configuration (a frozen dataclass) plus a builder that adds its bodies to an
``MjSpec`` under a base body whose frame is the TCP: +z is the approach direction, the fingers
close along ±x. The scene (:mod:`grasplens.sim.scene`) sets that body's pose per hypothesis and
carries it on an actuated vertical lift joint, not a mocap body, so that it moves with a real
velocity and friction can carry the object. Simulation logic lives in ``grasplens.sim``, not here.
"""

from __future__ import annotations

import abc
from collections.abc import Mapping
from dataclasses import dataclass

import mujoco
import numpy as np

__all__ = [
    "ENV_GROUP",
    "GRIPPER_GROUP",
    "LIMIT_SOLIMP",
    "LIMIT_SOLREF",
    "MAX_PARAMETER",
    "OBJECT_GROUP",
    "Gripper",
    "GripperBuild",
    "check_positive",
    "hard_limits",
    "mujoco_message",
]

# Collision bitmasks: gripper geoms never collide with each other; everything else collides.
GRIPPER_CONTYPE, GRIPPER_CONAFFINITY = 2, 1
OBJECT_CONTYPE, OBJECT_CONAFFINITY = 1, 3
ENV_CONTYPE, ENV_CONAFFINITY = 1, 3

# Geom groups (for rendering and for telling parts apart in a compiled model).
OBJECT_GROUP, GRIPPER_GROUP, ENV_GROUP = 0, 1, 2

# Joint limits that act as hard stops. MuJoCo's default limit (solref 0.02 s, solimp dmax 0.95)
# is a spring: a joint pressed into it settles past the limit by about
# (force / effective mass) x (1 - d) / (d k), k = 1 / (dmax timeconst)^2, which for the jaw's
# 80 N per finger on 1.1 kg is 1.4 mm per finger, so an empty close ended at -3 mm and the
# pads passed through each other. A 4 ms time constant (MuJoCo raises it to 2 timesteps if the
# step is longer) and an impedance of 0.99-0.999 leave a few micrometres at 0.002 s steps and
# under 0.1 mm at 0.005 s. A limit acts only while its joint is past it, so grasps that stop on
# the object are unchanged.
LIMIT_SOLREF: tuple[float, float] = (0.004, 1.0)
LIMIT_SOLIMP: tuple[float, float, float, float, float] = (0.99, 0.999, 0.001, 0.5, 2.0)


#: The largest value a parameter of a built-in gripper may take in its SI unit (m, kg, N,
#: N m, s, rad/s) unless its gripper gives a tighter one: far above any real hand, it refuses a
#: slip of digits (1e300 N) before MuJoCo turns it into NaN.
MAX_PARAMETER = 1e4


def mujoco_message(exc: BaseException) -> str:
    """MuJoCo's message in one line: its compiler errors run over several (``Error: ...``, then
    ``Element name 'x', id 2``), and an error is shown to a person as one line."""
    lines = [line.strip() for line in str(exc).splitlines() if line.strip()]
    return "; ".join(lines) or type(exc).__name__


def check_positive(
    gripper: object,
    label: str,
    names: tuple[str, ...],
    highs: Mapping[str, tuple[float, str]] | None = None,
) -> None:
    """Raise GripperError naming the first of ``names`` that is not a finite positive number
    up to its bound: ``highs[name]`` (value, unit) where given, else :data:`MAX_PARAMETER`."""
    from grasplens.errors import GripperError

    for name in names:
        value = getattr(gripper, name)
        is_real = isinstance(value, (int, float, np.integer, np.floating))
        if isinstance(value, bool) or not (is_real and np.isfinite(value) and value > 0):
            raise GripperError(f"{label} {name}={value!r}; expected a positive number")
        high, unit = (highs or {}).get(name, (MAX_PARAMETER, ""))
        if value > high:
            raise GripperError(
                f"{label} {name}={value!r}; expected a positive number up to {high:g}"
                + (f" {unit}" if unit else " (SI units)")
            )


def hard_limits(joint: mujoco.MjsJoint) -> mujoco.MjsJoint:
    """Give a limited joint the hard-stop limit of every built-in gripper (LIMIT_SOLREF/SOLIMP)."""
    joint.solref_limit = LIMIT_SOLREF
    joint.solimp_limit = LIMIT_SOLIMP
    return joint


@dataclass(frozen=True)
class GripperBuild:
    """Names, inside a compiled scene, of what a trial needs to drive and watch a gripper.

    finger_geoms[i] lists the geoms of finger i (contacts on them count as finger i).
    """

    actuators: tuple[str, ...]
    joints: tuple[str, ...]
    finger_geoms: tuple[tuple[str, ...], ...]


class Gripper(abc.ABC):
    """A gripper model usable in every context.

    Subclasses are frozen dataclasses holding the gripper's parameters.
    """

    name: str

    #: Fingers that must still touch the object after the lift for a success.
    min_contact_fingers: int = 2

    @property
    @abc.abstractmethod
    def preshapes(self) -> tuple[str, ...]:
        """Names of the preshapes; the first is the default."""

    @abc.abstractmethod
    def build(self, spec: mujoco.MjSpec, base: mujoco.MjsBody) -> GripperBuild:
        """Add the gripper's geoms and finger bodies to ``base`` (the TCP frame)."""

    @abc.abstractmethod
    def open_qpos(self, preshape: str) -> np.ndarray:
        """Joint positions of the open preshape, ordered as ``GripperBuild.joints``."""

    @abc.abstractmethod
    def close_ctrl(self, preshape: str) -> np.ndarray:
        """Actuator controls of the closing target, ordered as ``GripperBuild.actuators``."""

    @abc.abstractmethod
    def closed_qpos(self, preshape: str) -> np.ndarray:
        """Joint positions the closing command drives towards (``GripperBuild.joints`` order)."""

    @abc.abstractmethod
    def opening(self, qpos: np.ndarray) -> float:
        """A scalar summary of how open the hand is (m) from its joint positions."""

    def config(self) -> dict:
        """JSON-friendly parameters, stored in run.json."""
        from dataclasses import asdict

        return {"name": self.name, **asdict(self)}  # type: ignore[call-overload]

    def check_preshape(self, preshape: str) -> str:
        from grasplens.errors import GripperError

        if preshape not in self.preshapes:
            raise GripperError(
                f"gripper {self.name!r} has no preshape {preshape!r}; "
                f"expected one of {', '.join(self.preshapes)}"
            )
        return preshape

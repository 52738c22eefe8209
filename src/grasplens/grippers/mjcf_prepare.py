"""Making a user's gripper model attachable under a scene's TCP body: the edits to its ``MjSpec``.

The model is attached unchanged in its kinematics and dynamics; only what the scene needs is
adjusted. What sits in the model's own world body (geoms, lights, cameras, sites other than the
TCP site) and its keyframes are dropped; unnamed bodies, geoms and joints get names; every geom
that collides in the model gets the gripper's collision bitmasks and group (so the hand never
collides with itself but does with the object and the table) and priority 0 (so the object's
friction rules its contacts with the fingers); geoms that collide with nothing in the model
(visual meshes) stay visual; every body gets gravity compensation, as the built-in hands. The
adapter may add a TCP site on a body and position servos on joints (URDF has neither). This
module neither reads files nor checks names (see :mod:`grasplens.grippers.mjcf_adapter`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np

from grasplens.geometry.se3 import SE3
from grasplens.grippers.base import GRIPPER_CONAFFINITY, GRIPPER_CONTYPE, GRIPPER_GROUP

__all__ = [
    "ADDED_TCP_SITE",
    "AddedActuator",
    "SpecSettings",
    "prepare_spec",
    "take_scene_globals",
]

ADDED_TCP_SITE = "grasplens_tcp"  # the site added where the adapter gives [tcp] on a body
_OPTION_FIELDS = tuple(n for n in dir(mujoco.MjSpec().option) if not n.startswith("_"))
_SIZE_FIELDS = ("memory", "nconmax", "nemax", "njmax", "nkey", "nstack", "nuserdata") + tuple(
    n for n in dir(mujoco.MjSpec()) if n.startswith("nuser_")
)
_DIRECT = {
    mujoco.mjtObj.mjOBJ_GEOM: "geoms",
    mujoco.mjtObj.mjOBJ_LIGHT: "lights",
    mujoco.mjtObj.mjOBJ_CAMERA: "cameras",
    mujoco.mjtObj.mjOBJ_SITE: "sites",
    mujoco.mjtObj.mjOBJ_JOINT: "joints",
}


@dataclass(frozen=True)
class AddedActuator:
    """A position servo the adapter adds to a model that has none (URDF).

    kp : N/m or N m/rad; kv : N s/m or N m s/rad; forcerange : N or N m; ctrlrange : m or rad.
    """

    name: str
    joint: str
    kp: float
    kv: float = 0.0
    forcerange: tuple[float, float] | None = None
    ctrlrange: tuple[float, float] | None = None


@dataclass(frozen=True)
class SpecSettings:
    """What the adapter says that changes the model before it is compiled.

    tcp_site : the model's TCP site (kept in its world body), or None when ``tcp_body`` is set.
    tcp_body, tcp_pose : the body a TCP site is added to, and T_body_tcp (identity if None).
    """

    tcp_site: str | None
    tcp_body: str | None
    tcp_pose: SE3 | None
    added_actuators: tuple[AddedActuator, ...]


def prepare_spec(spec: mujoco.MjSpec, settings: SpecSettings) -> None:
    """Make a freshly loaded model attachable, in place: identical for the loader's check and
    for every scene's copy."""
    # A URDF's fixed root link would otherwise be fused into the world body and lost.
    spec.compiler.fusestatic = False
    _drop_world_contents(spec, settings.tcp_site)
    _name_unnamed(spec)
    _make_collide_as_gripper(spec)
    if settings.tcp_body is not None:
        pose = settings.tcp_pose or SE3()
        spec.body(settings.tcp_body).add_site(
            name=ADDED_TCP_SITE, pos=list(pose.pos), quat=list(pose.quat)
        )
    for act in settings.added_actuators:
        _add_servo(spec, act)


def take_scene_globals(child: mujoco.MjSpec, spec: mujoco.MjSpec) -> None:
    """Give the model the scene's physics options and sizes before it is attached.

    The scene's values win anyway; a model made to be simulated alone that sets its own (a
    timestep, an integrator, memory) would otherwise make MuJoCo warn at every scene built, and
    append each warning to MUJOCO_LOG.TXT in the working folder.
    """
    for name in _OPTION_FIELDS:
        value = getattr(spec.option, name)
        setattr(child.option, name, value.copy() if isinstance(value, np.ndarray) else value)
    for name in _SIZE_FIELDS:
        setattr(child, name, getattr(spec, name))


def _drop_world_contents(spec: mujoco.MjSpec, tcp_site: str | None) -> None:
    """What sits in the model's own world (a floor, lights, cameras) does not belong to a hand."""
    world = spec.worldbody
    for kind in (mujoco.mjtObj.mjOBJ_GEOM, mujoco.mjtObj.mjOBJ_LIGHT, mujoco.mjtObj.mjOBJ_CAMERA):
        for element in list(_direct(world, kind)):
            spec.delete(element)
    for element in list(_direct(world, mujoco.mjtObj.mjOBJ_SITE)):
        if element.name != tcp_site:
            spec.delete(element)
    for key in list(spec.keys):  # sized for the model alone, wrong in a scene
        spec.delete(key)


def _name_unnamed(spec: mujoco.MjSpec) -> None:
    """Scenes find geoms and joints by name, and MuJoCo does not prefix empty names."""
    world = spec.worldbody
    taken = {e.name for e in [*spec.bodies, *spec.geoms, *spec.joints] if e.name}
    for i, body in enumerate(spec.bodies):
        if body is not world and not body.name:
            body.name = _fresh(f"body{i}", taken)
    for body in spec.bodies:
        for k, geom in enumerate(_direct(body, mujoco.mjtObj.mjOBJ_GEOM)):
            if not geom.name:
                geom.name = _fresh(f"{body.name}_geom{k}", taken)
        for k, joint in enumerate(_direct(body, mujoco.mjtObj.mjOBJ_JOINT)):
            if not joint.name:
                joint.name = _fresh(f"{body.name}_joint{k}", taken)


def _make_collide_as_gripper(spec: mujoco.MjSpec) -> None:
    """Gravity compensation on every body; the gripper's bitmasks, group and priority 0 on every
    geom that collides in the model."""
    world = spec.worldbody
    for body in spec.bodies:
        if body is world:
            continue
        body.gravcomp = 1.0
        for geom in _direct(body, mujoco.mjtObj.mjOBJ_GEOM):
            geom.group = GRIPPER_GROUP
            if geom.contype == 0 and geom.conaffinity == 0:
                continue  # visual only: making it collide would double the collision shape
            geom.contype, geom.conaffinity = GRIPPER_CONTYPE, GRIPPER_CONAFFINITY
            geom.priority = 0


def _add_servo(spec: mujoco.MjSpec, act: AddedActuator) -> None:
    """A position servo on ``act.joint``: force = kp (ctrl - q) - kv qdot."""
    kw: dict[str, Any] = {}
    if act.forcerange is not None:
        kw.update(forcerange=list(act.forcerange), forcelimited=True)
    if act.ctrlrange is not None:
        kw.update(ctrlrange=list(act.ctrlrange), ctrllimited=True)
    spec.add_actuator(
        name=act.name,
        target=act.joint,
        trntype=mujoco.mjtTrn.mjTRN_JOINT,
        gaintype=mujoco.mjtGain.mjGAIN_FIXED,
        biastype=mujoco.mjtBias.mjBIAS_AFFINE,
        gainprm=[act.kp] + [0] * 9,
        biasprm=[0, -act.kp, -act.kv] + [0] * 7,
        **kw,
    )


def _direct(body: mujoco.MjsBody, kind: mujoco.mjtObj) -> list:
    """Elements of ``kind`` that belong to ``body`` itself, not to its descendants."""
    return list(getattr(body, _DIRECT[kind]))


def _fresh(name: str, taken: set[str]) -> str:
    candidate, k = name, 1
    while candidate in taken:
        candidate, k = f"{name}_{k}", k + 1
    taken.add(candidate)
    return candidate

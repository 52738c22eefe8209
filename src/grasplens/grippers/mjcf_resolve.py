"""Resolving a gripper adapter's names against the compiled model: TCP, fingers, actuators,
joints, preshapes and the opening.

:func:`resolve` is the expensive step of loading a user gripper (it compiles the model once, at
``qpos0``, to read the TCP frame, the finger subtrees and the servos' targets); every name the
adapter gives is checked here and an unknown one is an error listing the names the model has.
The adapter's format is described in :mod:`grasplens.grippers.mjcf_adapter`. This module
neither reads files nor caches (see :mod:`grasplens.grippers.mjcf`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from grasplens.errors import GripperError
from grasplens.geometry.se3 import SE3
from grasplens.grippers.base import mujoco_message
from grasplens.grippers.mjcf_adapter import (
    EXAMPLE_LINE,
    MAX_OPENING,
    MAX_OPENING_WEIGHT,
    PRESHAPE_KEYS,
    Adapter,
    listing,
    spec_settings,
)
from grasplens.grippers.mjcf_prepare import ADDED_TCP_SITE, AddedActuator, prepare_spec

__all__ = ["MjcfPreshape", "Resolved", "resolve"]

_GRIPPER_JOINT_TYPES = (mujoco.mjtJoint.mjJNT_SLIDE.value, mujoco.mjtJoint.mjJNT_HINGE.value)


@dataclass(frozen=True)
class MjcfPreshape:
    """One preshape, every vector ordered as the gripper's actuators or joints."""

    name: str
    close_ctrl: tuple[float, ...]
    open_qpos: tuple[float, ...]
    closed_qpos: tuple[float, ...]  # NaN where no position actuator says where a joint goes


@dataclass(frozen=True)
class Resolved:
    """Everything the adapter says, checked against the model: the fields of an ``MjcfGripper``
    that do not come from its files. pose_model_tcp : T_model_tcp at qpos0."""

    name: str
    tcp_site: str | None
    tcp_body: str | None
    tcp_pose: SE3 | None
    fingers: tuple[str, ...]
    actuators: tuple[str, ...]
    joints: tuple[str, ...]
    finger_geoms: tuple[tuple[str, ...], ...]
    shapes: tuple[MjcfPreshape, ...]
    opening_weights: tuple[float, ...]
    opening_offset: float
    pose_model_tcp: SE3
    added_actuators: tuple[AddedActuator, ...]


@dataclass(frozen=True)
class _Actuation:
    """The actuators a preshape drives (names and ids in the compiled model) and the joints of
    the gripper (names and ids), each in the gripper's order; every actuator of the model."""

    actuators: list[str]
    act_ids: list[int]
    joints: list[str]
    joint_ids: list[int]
    model_actuators: list[str]


def resolve(adapter: Adapter, spec: mujoco.MjSpec) -> tuple[Resolved, mujoco.MjSpec]:
    """The adapter resolved against a freshly loaded ``spec``, and a copy of the spec prepared
    for attaching (taken before compiling: compiling changes it). ``spec`` is prepared and
    compiled in place.

    Raises
    ------
    GripperError
        The adapter lacks a key, has a value of the wrong type or names something the model does
        not have; the model has a free joint or does not compile.
    """
    settings = spec_settings(adapter, spec)
    _refuse_free_joints(spec, adapter.model)
    prepare_spec(spec, settings)
    attachable = spec.copy()
    m = _compile(spec, adapter.model)
    d = mujoco.MjData(m)
    mujoco.mj_kinematics(m, d)
    site = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, settings.tcp_site or ADDED_TCP_SITE)
    pose_model_tcp = SE3.from_matrix(
        np.block([[d.site_xmat[site].reshape(3, 3), d.site_xpos[site][:, None]], [0, 0, 0, 1]])
    )
    fingers, subtrees, finger_geoms = _fingers(adapter, m)
    actuation = _actuation(adapter, m, subtrees)
    preshapes = adapter.raw["preshapes"]  # a table: _actuation checked it
    shapes = tuple(
        _preshape(adapter, m, name, entry, actuation) for name, entry in preshapes.items()
    )
    weights = _opening_weights(adapter, actuation.joints)
    return Resolved(
        name=_name(adapter),
        tcp_site=settings.tcp_site,
        tcp_body=settings.tcp_body,
        tcp_pose=settings.tcp_pose,
        fingers=tuple(fingers),
        actuators=tuple(actuation.actuators),
        joints=tuple(actuation.joints),
        finger_geoms=finger_geoms,
        shapes=shapes,
        opening_weights=weights,
        opening_offset=adapter.bounded(
            adapter.raw.get("opening_offset", 0.0),
            "opening_offset",
            0.0,
            MAX_OPENING,
            f"an opening from 0 to {MAX_OPENING:g} m (the opening when every opening joint is 0)",
        ),  # fmt: skip
        pose_model_tcp=pose_model_tcp,
        added_actuators=settings.added_actuators,
    ), attachable


def _refuse_free_joints(spec: mujoco.MjSpec, model: Path) -> None:
    for joint in spec.joints:
        if joint.type == mujoco.mjtJoint.mjJNT_FREE:
            raise GripperError(
                f"gripper model {str(model)!r}: body {joint.parent.name!r} has a free joint "
                f"{joint.name!r}; a gripper hangs from the scene's TCP, so remove the free joint"
            )


def _compile(spec: mujoco.MjSpec, model: Path) -> mujoco.MjModel:
    try:
        return spec.compile()
    except Exception as exc:  # MuJoCo raises ValueError with its compiler message
        raise GripperError(
            f"cannot compile gripper model {str(model)!r}: {mujoco_message(exc)}"
        ) from exc


def _names(m: mujoco.MjModel, kind: mujoco.mjtObj, n: int) -> list[str]:
    """The names of elements 0 .. n-1 of ``kind`` ("" where unnamed)."""
    return [mujoco.mj_id2name(m, kind, i) or "" for i in range(n)]


def _fingers(
    adapter: Adapter, m: mujoco.MjModel
) -> tuple[list[str], list[set[int]], tuple[tuple[str, ...], ...]]:
    """(finger bodies, body ids of each finger's subtree, geom names of each finger): the
    subtrees must be disjoint and each must have a geom."""
    body_names = _names(m, mujoco.mjtObj.mjOBJ_BODY, m.nbody)
    if "fingers" not in adapter.raw:
        raise adapter.error(f"lacks fingers = [...]; its bodies are: {listing(body_names[1:])}")
    fingers = adapter.names(adapter.raw["fingers"], "fingers")
    roots = []
    for f in fingers:
        if f not in body_names:
            raise adapter.unknown("body", f, body_names[1:], "fingers")
        roots.append(body_names.index(f))
    subtrees = [{b for b in range(m.nbody) if _is_descendant(m, b, root)} for root in roots]
    for i in range(len(fingers)):
        for j in range(i + 1, len(fingers)):
            if subtrees[i] & subtrees[j]:
                raise adapter.error(
                    f"fingers {fingers[i]!r} and {fingers[j]!r} share bodies; "
                    "list each finger's root body once"
                )
    geom_names = _names(m, mujoco.mjtObj.mjOBJ_GEOM, m.ngeom)
    finger_geoms = []
    for f, bodies in zip(fingers, subtrees, strict=True):
        geoms = [g for g in range(m.ngeom) if m.geom_bodyid[g] in bodies]
        if not geoms:
            raise adapter.error(f"finger {f!r} has no geoms; a finger must be able to touch")
        finger_geoms.append(tuple(geom_names[g] for g in geoms))
    return fingers, subtrees, tuple(finger_geoms)


def _actuation(adapter: Adapter, m: mujoco.MjModel, subtrees: list[set[int]]) -> _Actuation:
    """The actuators of the first preshape's close table, in its order; the joints they drive,
    then the finger subtrees' joints (hinges and slides only)."""
    actuator_names = _names(m, mujoco.mjtObj.mjOBJ_ACTUATOR, m.nu)
    actuators, act_ids = _closing_actuators(adapter, actuator_names)
    joint_ids: list[int] = []
    for u in act_ids:
        for j in _driven_joints(m, u):
            if j not in joint_ids:
                joint_ids.append(j)
    for bodies in subtrees:
        for j in range(m.njnt):
            if m.jnt_bodyid[j] in bodies and j not in joint_ids:
                joint_ids.append(j)
    joint_names = _names(m, mujoco.mjtObj.mjOBJ_JOINT, m.njnt)
    for j in joint_ids:
        if int(m.jnt_type[j]) not in _GRIPPER_JOINT_TYPES:
            raise adapter.error(
                f"gripper joint {joint_names[j]!r} is a {mujoco.mjtJoint(m.jnt_type[j]).name}; "
                "expected hinge or slide joints only"
            )
    joints = [joint_names[j] for j in joint_ids]
    return _Actuation(actuators, act_ids, joints, joint_ids, actuator_names)


def _closing_actuators(adapter: Adapter, actuator_names: list[str]) -> tuple[list[str], list[int]]:
    """(names, ids) of the actuators the first preshape's close table names, in its order;
    actuator_names : every actuator of the compiled model, by id."""
    raw = adapter.raw
    if "preshapes" not in raw or not raw["preshapes"]:
        raise adapter.error(f"lacks [preshapes.<name>] tables; {EXAMPLE_LINE}")
    preshapes = adapter.table(raw["preshapes"], "[preshapes]")
    first_name, first = next(iter(preshapes.items()))
    first = adapter.table(first, f"[preshapes.{first_name}]")
    if "close" not in first:
        raise adapter.error(f"[preshapes.{first_name}] lacks close = {{ actuator = ctrl, ... }}")
    actuators = list(adapter.table(first["close"], f"[preshapes.{first_name}] close"))
    if not actuators:
        raise adapter.error(
            f"[preshapes.{first_name}] close names no actuator; expected "
            "{ actuator = ctrl, ... } for the actuators that close the hand"
        )
    for act in actuators:
        if act not in actuator_names:
            raise adapter.unknown(
                "actuator", act, actuator_names, f"[preshapes.{first_name}] close"
            )
    return actuators, [actuator_names.index(act) for act in actuators]


def _preshape(
    adapter: Adapter, m: mujoco.MjModel, name: str, entry: Any, actuation: _Actuation
) -> MjcfPreshape:
    """One ``[preshapes.NAME]`` table: its open and close ctrl, and the joint positions they
    give (``qpos`` overriding the open ones)."""
    where = f"[preshapes.{name}]"
    entry = adapter.table(entry, where)
    adapter.check_keys(entry, PRESHAPE_KEYS, where)
    ctrls = {
        key: _preshape_ctrl(adapter, entry, key, where, actuation) for key in ("open", "close")
    }
    act_ids, joint_ids, joints = actuation.act_ids, actuation.joint_ids, actuation.joints
    open_q = _servo_targets(m, act_ids, ctrls["open"], joint_ids, default=m.qpos0)
    closed_q = _servo_targets(m, act_ids, ctrls["close"], joint_ids, default=None)
    for joint, value in adapter.table(entry.get("qpos", {}), f"{where} qpos").items():
        if joint not in joints:
            raise adapter.unknown("gripper joint", joint, joints, f"{where} qpos")
        open_q[joints.index(joint)] = adapter.number(value, f"{where} qpos {joint}")
    return MjcfPreshape(
        name=name,
        close_ctrl=tuple(map(float, ctrls["close"])),
        open_qpos=tuple(map(float, open_q)),
        closed_qpos=tuple(map(float, closed_q)),
    )


def _preshape_ctrl(
    adapter: Adapter, entry: dict, key: str, where: str, actuation: _Actuation
) -> np.ndarray:
    """The ``open`` or ``close`` table of one preshape: (u,) ctrl in the gripper's actuator
    order; it must name exactly the actuators of the first close table."""
    actuators = actuation.actuators
    if key not in entry:
        raise adapter.error(f"{where} lacks {key} = {{ {', '.join(actuators)} }}")
    values = adapter.table(entry[key], f"{where} {key}")
    actuator_names = actuation.model_actuators
    for act in values:
        if act not in actuator_names:
            raise adapter.unknown("actuator", act, actuator_names, f"{where} {key}")
    missing = [act for act in actuators if act not in values]
    extra = [act for act in values if act not in actuators]
    if missing or extra:
        raise adapter.error(
            f"{where} {key} must set exactly the actuators the gripper closes with "
            f"({', '.join(actuators)}); "
            + (f"it lacks {', '.join(missing)}" if missing else "")
            + ("; " if missing and extra else "")
            + (f"it adds {', '.join(extra)}" if extra else "")
        )
    return np.array([adapter.number(values[act], f"{where} {key} {act}") for act in actuators])


def _opening_weights(adapter: Adapter, joints: list[str]) -> tuple[float, ...]:
    """``opening_joints`` as one weight per gripper joint; empty without it (opening is NaN)."""
    if "opening_joints" not in adapter.raw:
        return ()
    spec_w = adapter.raw["opening_joints"]
    if isinstance(spec_w, list):
        spec_w = {j: 1.0 for j in adapter.names(spec_w, "opening_joints")}
    spec_w = adapter.table(spec_w, "opening_joints")
    w = np.zeros(len(joints))
    for joint, value in spec_w.items():
        if joint not in joints:
            raise adapter.unknown("gripper joint", joint, joints, "opening_joints")
        w[joints.index(joint)] = adapter.bounded(
            value, f"opening_joints {joint}", -MAX_OPENING_WEIGHT, MAX_OPENING_WEIGHT,
            f"a weight from -{MAX_OPENING_WEIGHT:g} to {MAX_OPENING_WEIGHT:g} (m per joint unit)",
        )  # fmt: skip
    return tuple(map(float, w))


def _name(adapter: Adapter) -> str:
    name = adapter.raw.get("name", adapter.model.stem)
    if not isinstance(name, str) or not name:
        raise adapter.error(f"name = {name!r}; expected a non-empty string")
    return name


def _is_descendant(m: mujoco.MjModel, body: int, root: int) -> bool:
    while body > 0:
        if body == root:
            return True
        body = int(m.body_parentid[body])
    return root == 0


def _driven_joints(m: mujoco.MjModel, actuator: int) -> list[int]:
    """Joints an actuator moves directly: its joint, or the joints its fixed tendon couples."""
    trn = int(m.actuator_trntype[actuator])
    target = int(m.actuator_trnid[actuator, 0])
    if trn in (mujoco.mjtTrn.mjTRN_JOINT.value, mujoco.mjtTrn.mjTRN_JOINTINPARENT.value):
        return [target]
    if trn == mujoco.mjtTrn.mjTRN_TENDON.value:
        adr, num = m.tendon_adr[target], m.tendon_num[target]
        return [
            int(m.wrap_objid[w])
            for w in range(adr, adr + num)
            if int(m.wrap_type[w]) == mujoco.mjtWrap.mjWRAP_JOINT.value
        ]
    return []


def _servo_targets(
    m: mujoco.MjModel,
    act_ids: list[int],
    ctrl: np.ndarray,
    joint_ids: list[int],
    default: np.ndarray | None,
) -> np.ndarray:
    """Where position servos on single joints settle for ``ctrl``; ``default`` elsewhere.

    ctrl : (u,) float, ordered as ``act_ids``; default : (nq,) qpos to read other joints from,
    or None for NaN. Returns (j,) float, ordered as ``joint_ids`` (m or rad).
    """
    q = np.array(
        [np.nan if default is None else default[m.jnt_qposadr[j]] for j in joint_ids], dtype=float
    )
    for u, c in zip(act_ids, ctrl, strict=True):
        kp, bias = m.actuator_gainprm[u, 0], m.actuator_biasprm[u, :2]
        is_servo = (
            int(m.actuator_gaintype[u]) == mujoco.mjtGain.mjGAIN_FIXED.value
            and int(m.actuator_biastype[u]) == mujoco.mjtBias.mjBIAS_AFFINE.value
            and kp > 0
            and bias[0] == 0
            and math.isclose(bias[1], -kp)
        )
        if not is_servo or int(m.actuator_trntype[u]) != mujoco.mjtTrn.mjTRN_JOINT.value:
            continue
        j = int(m.actuator_trnid[u, 0])
        if m.actuator_ctrllimited[u]:
            c = np.clip(c, *m.actuator_ctrlrange[u])
        target = c / m.actuator_gear[u, 0]
        if m.jnt_limited[j]:
            target = np.clip(target, *m.jnt_range[j])
        q[joint_ids.index(j)] = target
    return q

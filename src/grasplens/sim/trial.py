"""One grasp trial in a compiled scene: collision filter, close, lift, hold, (shake,) classify.

The trial ends as soon as its outcome is decided (nothing touched after closing → no lift;
object left behind during the lift → stop), because the cheapest MuJoCo step is the one not
taken. MuJoCo problems (warnings, NaN, divergence) become a ``sim_failure`` outcome with a
reason; a trial never raises for them. Everything recorded is in the object frame.
Not here: reading contacts (:mod:`grasplens.sim.contacts`), grip rule (:mod:`grasplens.sim.grip`).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np
from numpy.typing import ArrayLike

from grasplens._small_arrays import all_, any_, largest, norm
from grasplens.geometry.se3 import SE3, quat_multiply, rotate
from grasplens.sim.contacts import (
    SUNK_SHARE_LIMIT,
    FingerContacts,
    finger_contacts,
    fingers_sank_through,
    trial_views,
)
from grasplens.sim.protocol import (
    CHECK_EVERY,
    DIVERGED_SPEED,
    OUTCOMES,
    STOP_SPEED,
    TRIAL_VERSION,
    TrialResult,
    closing_measures,
    collision_result,
    dropped_result,
    failure_result,
    hold_verdict,
    initial_qpos,
    left_behind,
    minimum_jerk,
    missed_result,
    sank_reason,
    shaken_off,
    trial_plan,
)
from grasplens.sim.scene import PAIR_GRIPPER_ENV, PAIR_GRIPPER_OBJECT, PAIR_OTHER, Scene
from grasplens.sim.scene_cache import TrialPlan, TrialViews

__all__ = [
    "OUTCOMES",
    "SUNK_SHARE_LIMIT",
    "TRIAL_VERSION",
    "TrialResult",
    "close_grasp",
    "collision_result",
    "fingers_sank_through",
    "initial_qpos",
    "minimum_jerk",
    "open_gripper_collision",
    "run_trial",
    "run_trial_world",
    "tcp_in_world",
]


_BADQACC = int(mujoco.mjtWarning.mjWARN_BADQACC)
# The collision outcome of the worst penetrating pair (see _worst_penetration).
# Keyed by plain ints: _worst_penetration returns the code as an int (no enum call per trial).
_COLLISION_OF_PAIR: dict[int, str] = {
    PAIR_GRIPPER_OBJECT: "object_collision",
    PAIR_GRIPPER_ENV: "collision",
}


class _SimFailure(Exception):
    """Internal: the physics went wrong; becomes a sim_failure outcome."""


def _check_physics(v: TrialViews) -> None:
    """Raise _SimFailure on any MuJoCo warning, non-finite state or runaway speed."""
    counts = v.warnings
    if any_(counts):
        names = [mujoco.mjtWarning(i).name for i in np.flatnonzero(counts)]
        raise _SimFailure("MuJoCo warning: " + ", ".join(names))
    if not (all_(np.isfinite(v.qpos)) and all_(np.isfinite(v.qvel))):
        raise _SimFailure("NaN or infinite state")
    _check_speed(v)


def _check_speed(v: TrialViews) -> np.ndarray:
    """The cheap check run every few steps (returns |qvel|, valid until the next call); the
    full one ends each phase.

    MuJoCo resets the state itself on a bad acceleration (and counts a BADQACC warning), so a
    blow-up shows here as that warning or as a runaway speed, never as NaN that persists.
    """
    if v.warnings[_BADQACC]:
        raise _SimFailure("MuJoCo warning: mjWARN_BADQACC (unstable simulation, state reset)")
    speed = np.abs(v.qvel, out=v.speed)
    top = largest(speed)
    if top > DIVERGED_SPEED:
        raise _SimFailure(f"diverged: speed {top:.3g} > {DIVERGED_SPEED}")
    return speed


def _worst_penetration(scene: Scene) -> int:
    """The highest ``PAIR_*`` code among the pairs that penetrate deeper than the collision
    tolerance in the current configuration (gripper-object outranks gripper-environment);
    PAIR_OTHER when nothing does."""
    d = scene.data
    if d.ncon == 0:
        return PAIR_OTHER
    contact = d.contact  # a new wrapper at each access: read once
    deep = contact.dist < -scene.options.collision_tolerance
    if not any_(deep):
        return PAIR_OTHER
    geom = contact.geom[deep]
    return int(largest(scene.pair_kind[geom[:, 0], geom[:, 1]]))


def _object_pose(v: TrialViews, com_obj: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The object frame's world position (3,) and rotation matrix (3, 3), from its free joint
    (which holds the centre of mass, com_obj (3,) m in the object frame: the frame's origin
    is that far behind it)."""
    q = v.object_qpos
    flat = np.empty(9)
    mujoco.mju_quat2Mat(flat, q[3:])
    rot = flat.reshape(3, 3)
    return q[:3] - rot @ com_obj, rot


def _object_in_tcp(v: TrialViews) -> np.ndarray:
    """The object's centre of mass expressed in the TCP frame (m).

    The centre of mass, not the object frame's origin: the origin can lie anywhere in the mesh
    file, and metres from the mass a small rotation would move it centimetres.
    """
    return v.tcp_rot_t @ (v.object_qpos[:3] - v.tcp_pos)


def run_trial(scene: Scene, pose_obj_tcp: SE3, preshape: str) -> TrialResult:
    """Try one grasp hypothesis: TCP pose in the object frame, gripper preshape.

    The pose reaches the world exactly as in a batch (:func:`tcp_in_world`), so a stored
    hypothesis replays its stored trial.
    """
    return run_trial_world(
        scene, *tcp_in_world(scene, pose_obj_tcp.pos, pose_obj_tcp.quat), preshape
    )


def tcp_in_world(
    scene: Scene, pos_obj_tcp: ArrayLike, quat_obj_tcp: ArrayLike
) -> tuple[np.ndarray, np.ndarray]:
    """TCP poses from the object frame to the world: (..., 3) m and (..., 4) wxyz, row by row.

    Element-wise arithmetic, so each row has the same bits alone or in a batch.
    """
    world = scene.pose_world_obj
    pos = rotate(world.rotation, np.asarray(pos_obj_tcp, dtype=float)) + world.translation
    return pos, quat_multiply(np.array(world.quat), np.asarray(quat_obj_tcp, dtype=float))


def run_trial_world(
    scene: Scene, pos_world_tcp: np.ndarray, quat_world_tcp: np.ndarray, preshape: str
) -> TrialResult:
    """Like :func:`run_trial` with the TCP pose already in the world frame (batches use this).

    pos_world_tcp : (3,) float, m. quat_world_tcp : (4,) float, wxyz.
    """
    start = time.perf_counter()
    try:
        result = _run(scene, pos_world_tcp, quat_world_tcp, preshape)
    except _SimFailure as exc:
        result = _failure(scene, str(exc))
    except mujoco.FatalError as exc:  # pragma: no cover - MuJoCo aborts on corrupt models only
        result = _failure(scene, f"MuJoCo error: {exc}")
    result.wall_time = time.perf_counter() - start
    return result


def _failure(scene: Scene, reason: str) -> TrialResult:
    """A sim_failure with the steps taken until then (time counts from the trial's reset)."""
    return failure_result(scene, reason, scene.data.time)


def open_gripper_collision(
    scene: Scene, pos_world_tcp: np.ndarray, quat_world_tcp: np.ndarray, preshape: str
) -> str | None:
    """MuJoCo's verdict on the open gripper placed at a TCP pose, before any dynamics.

    "object_collision" if it penetrates the object (deeper than the collision tolerance),
    else "collision" if it penetrates the environment, else None. Only positions and contacts
    are computed (no reset, no dynamics). Leaves the TCP pose set in the model for the trial.
    """
    m, d, v = scene.model, scene.data, trial_views(scene)
    v.tcp_body_pos[:] = pos_world_tcp
    v.tcp_body_quat[:] = quat_world_tcp
    v.qpos[:] = initial_qpos(scene, preshape)
    mujoco.mj_kinematics(m, d)
    mujoco.mj_collision(m, d)
    return _COLLISION_OF_PAIR.get(_worst_penetration(scene))


def close_grasp(scene: Scene, pose_obj_tcp: SE3, preshape: str) -> str | None:
    """Place the open gripper and close it, and stop there: the scene is left in the state a
    trial lifts from (for pictures of the grasp). Returns the collision outcome, or None.
    """
    pos_world, quat_world = tcp_in_world(scene, pose_obj_tcp.pos, pose_obj_tcp.quat)
    collision = open_gripper_collision(scene, pos_world, quat_world, preshape)
    if collision is not None:
        return collision
    try:
        _close(scene, preshape)
    except _SimFailure:
        return "sim_failure"
    return None


def _run(
    scene: Scene, pos_world_tcp: np.ndarray, quat_world_tcp: np.ndarray, preshape: str
) -> TrialResult:
    """Place the open gripper, close, lift and hold; the trial's result."""
    collision = open_gripper_collision(scene, pos_world_tcp, quat_world_tcp, preshape)
    if collision is not None:
        return collision_result(collision)
    closed = _close(scene, preshape)
    if len(closed.contacts.finger) == 0:
        return missed_result(closed.measured, scene.data.time, closed.steps)
    return _lift_and_hold(scene, closed)


@dataclass(frozen=True)
class _Closed:
    """Where a trial stands once the fingers have closed: what the lift starts from."""

    plan: TrialPlan
    steps: int  # MuJoCo steps taken since the reset
    contacts: FingerContacts  # finger-object contacts after closing
    measured: dict[str, Any]  # TrialResult attributes measured up to here, by name


def _close(scene: Scene, preshape: str) -> _Closed:
    """Reset the trial and close the fingers until they stop (or time runs out).

    The open gripper must already be placed, without collision, by
    :func:`open_gripper_collision`. Raises _SimFailure.
    """
    m, d = scene.model, scene.data
    v = trial_views(scene)
    qpos0 = initial_qpos(scene, preshape)
    mujoco.mj_resetData(m, d)
    v.qpos[:] = qpos0

    plan = trial_plan(scene, preshape)
    start_obj = v.object_qpos[:3].copy()
    v.ctrl[scene.actuators] = plan.close_ctrl
    joint_dof = scene.joint_dof
    steps = 0
    while steps < plan.max_close:
        mujoco.mj_step(m, d, CHECK_EVERY)
        steps += CHECK_EVERY
        speed = _check_speed(v)
        if steps >= plan.min_close and largest(speed[joint_dof]) < STOP_SPEED:
            break
    _check_physics(v)
    sank = fingers_sank_through(scene, v)
    if sank is not None:
        raise _SimFailure(sank_reason(sank))
    disp_close = norm(v.object_qpos[:3] - start_obj)
    opening = scene.gripper.opening(v.qpos[scene.joint_qpos])
    pos_now, rot_now = _object_pose(v, scene.com_obj)
    contacts = finger_contacts(scene, v, pos_now, rot_now)
    measured = closing_measures(scene, plan, contacts, pos_now, rot_now, opening, disp_close)
    return _Closed(plan, steps, contacts, measured)


def _move_watching(
    scene: Scene,
    v: TrialViews,
    speeds: np.ndarray,
    rel0: list[float],
    limit: float,
    steps: int,
    base: dict,
    reason: Callable[[float], str],
) -> TrialResult | None:
    """Drive the lift actuator chunk by chunk at ``speeds`` (m/s, one per chunk of
    CHECK_EVERY steps) and watch the object: a failure_dropped result (``reason(drift)``) as
    soon as its centre of mass has moved more than ``limit`` m relative to the TCP since
    ``rel0`` (3 floats, TCP frame); None if it stayed. ``steps`` were taken before. Raises
    _SimFailure."""
    m, d, lift_actuator = scene.model, scene.data, scene.lift_actuator
    for k, speed in enumerate(speeds.tolist()):
        v.ctrl[lift_actuator] = speed
        mujoco.mj_step(m, d, CHECK_EVERY)
        _check_speed(v)
        drift = math.dist(_object_in_tcp(v).tolist(), rel0)
        if drift > limit:
            return dropped_result(reason(drift), d.time, steps + (k + 1) * CHECK_EVERY, drift, base)
    v.ctrl[lift_actuator] = 0.0
    return None


def _lift_and_hold(scene: Scene, closed: _Closed) -> TrialResult:
    """Lift along world +z on a minimum-jerk profile (chunk by chunk, see trial_plan), hold,
    and judge. Raises _SimFailure."""
    m, d, opts = scene.model, scene.data, scene.options
    v, plan, steps, base = trial_views(scene), closed.plan, closed.steps, closed.measured
    rel0 = _object_in_tcp(v)
    rel0_list = rel0.tolist()  # math.dist reads floats, faster from a list than from an array
    # The lift allows twice the drop tolerance (the grip settles as it accelerates); the shake
    # (Shake, after the hold; none by default) the tolerance itself.
    dropped = _move_watching(scene, v, plan.lift_speeds, rel0_list, 2 * opts.drop_tolerance,
                             steps, base, left_behind)  # fmt: skip
    if dropped is not None:
        return dropped
    mujoco.mj_step(m, d, plan.hold_steps)
    steps += len(plan.lift_speeds) * CHECK_EVERY + plan.hold_steps
    _check_physics(v)
    if len(plan.shake_speeds):
        dropped = _move_watching(scene, v, plan.shake_speeds, rel0_list, opts.drop_tolerance,
                                 steps, base, shaken_off)  # fmt: skip
        if dropped is not None:
            return dropped
        steps += len(plan.shake_speeds) * CHECK_EVERY
        _check_physics(v)
    disp_lift = norm(_object_in_tcp(v) - rel0)
    held = finger_contacts(scene, v, *_object_pose(v, scene.com_obj)).finger
    return hold_verdict(scene, plan, closed.contacts, held, disp_lift, base, d.time, steps)

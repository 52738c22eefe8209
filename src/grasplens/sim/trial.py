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
from dataclasses import dataclass, field
from typing import Any

import mujoco
import numpy as np
from numpy.typing import ArrayLike

from grasplens._small_arrays import all_, any_, largest, norm
from grasplens.geometry.se3 import SE3, quat_multiply, rotate
from grasplens.outcomes import OUTCOMES
from grasplens.sim.contacts import (
    NO_FINGERS,
    NO_POINTS,
    NO_VALUES,
    SUNK_SHARE_LIMIT,
    FingerContacts,
    finger_contacts,
    fingers_sank_through,
    trial_views,
    visual_metrics,
)
from grasplens.sim.grip import grip_squeeze, squeeze
from grasplens.sim.scene import (
    PAIR_GRIPPER_ENV,
    PAIR_GRIPPER_OBJECT,
    PAIR_OTHER,
    Scene,
    free_joint_qpos,
)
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


#: The trial protocol's version, recorded in run.json: a database is not resumed with outcomes
#: judged another way. 2: hard joint limits, the 'caged' outcome, displacements of the centre of
#: mass, fingers that sank through the object give sim_failure.
TRIAL_VERSION = 2

_CHECK_EVERY = 10  # steps between checks of the stop conditions
_STOP_SPEED = 0.005  # m/s (or rad/s): fingers slower than this have stopped
_MIN_CLOSE_TIME = 0.05  # s: let the actuator build up before judging that fingers stopped
_DIVERGED_SPEED = 50.0  # m/s: faster than anything a grasp does
_BADQACC = int(mujoco.mjtWarning.mjWARN_BADQACC)
_COLLISION_REASONS = {
    "object_collision": "open gripper overlaps the object",
    "collision": "open gripper overlaps the environment",
}
# The collision outcome of the worst penetrating pair (see _worst_penetration).
# Keyed by plain ints: _worst_penetration returns the code as an int (no enum call per trial).
_COLLISION_OF_PAIR: dict[int, str] = {
    PAIR_GRIPPER_OBJECT: "object_collision",
    PAIR_GRIPPER_ENV: "collision",
}


def minimum_jerk(s: np.ndarray | float) -> np.ndarray | float:
    """Minimum-jerk profile 10s³ - 15s⁴ + 6s⁵ of normalised time s in [0, 1] (0 → 0, 1 → 1)."""
    s = np.clip(s, 0.0, 1.0)
    return s**3 * (10 - 15 * s + 6 * s**2)


@dataclass
class TrialResult:
    """The outcome of one hypothesis in one context, and what was measured on the way.

    Each attribute is the stored column of the same name (units and frames in
    :data:`grasplens.database.schema.TRIAL_COLUMNS`, the columns of origin ``RESULT`` and
    ``CONTACTS``; a test checks that the two agree). outcome is one of :data:`OUTCOMES`.
    contact_pos, contact_normal : (c, 3) float, object frame (m; unit, from finger into object).
    contact_force : (c,) float, N, normal force. contact_finger : (c,) int, finger index.
    disp_close, disp_lift : m, how far the object's centre of mass moved while closing (world)
    and, relative to the TCP, from the start of the lift to its end (or to the drop).
    """

    outcome: str
    reason: str | None = None
    contact_pos: np.ndarray = field(default_factory=lambda: NO_POINTS)
    contact_normal: np.ndarray = field(default_factory=lambda: NO_POINTS)
    contact_force: np.ndarray = field(default_factory=lambda: NO_VALUES)
    contact_finger: np.ndarray = field(default_factory=lambda: NO_FINGERS)
    finger_opening_cmd: float = float("nan")
    finger_opening: float = float("nan")
    disp_close: float = float("nan")
    disp_lift: float = float("nan")
    q1: float = float("nan")
    q2: float = float("nan")
    q3: float = float("nan")
    sim_time: float = 0.0
    wall_time: float = 0.0
    steps: int = 0

    @property
    def n_contacts(self) -> int:
        """Finger-object contacts after closing (the length of each contact array)."""
        return len(self.contact_force)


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
    if top > _DIVERGED_SPEED:
        raise _SimFailure(f"diverged: speed {top:.3g} > {_DIVERGED_SPEED}")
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


def initial_qpos(scene: Scene, preshape: str) -> np.ndarray:
    """qpos of a trial's start: object in its context pose, gripper open, lift at 0.

    Cached per preshape in the scene and shared by every trial, so it is read-only.
    """
    cached = scene.cache.qpos0
    if preshape not in cached:
        qpos = scene.model.qpos0.copy()
        oq = scene.object_qpos
        qpos[oq : oq + 7] = free_joint_qpos(scene.com_obj, scene.pose_world_obj)
        qpos[scene.joint_qpos] = scene.gripper.open_qpos(preshape)
        qpos.flags.writeable = False
        cached[preshape] = qpos
    return cached[preshape]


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
    t = scene.data.time
    return TrialResult(
        "sim_failure", reason=reason, sim_time=t, steps=round(t / scene.options.timestep)
    )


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


def collision_result(outcome: str) -> TrialResult:
    """The result of a hypothesis rejected before dynamics ("object_collision" or "collision")."""
    return TrialResult(outcome, reason=_COLLISION_REASONS[outcome])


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


def _trial_plan(scene: Scene, preshape: str) -> TrialPlan:
    """The scene's TrialPlan of ``preshape``, worked out at its first trial."""
    plan = scene.cache.plans.get(preshape)
    if plan is None:
        opts, gripper = scene.options, scene.gripper
        # The lift actuator integrates its ctrl (a speed): holding each chunk's mean speed of
        # the minimum-jerk profile puts the target exactly on the profile at every chunk's end.
        chunks = max(1, int(round(opts.lift_time / opts.timestep)) // _CHECK_EVERY)
        heights = scene.context.lift_height * minimum_jerk(np.arange(chunks + 1) / chunks)
        plan = scene.cache.plans[preshape] = TrialPlan(
            close_ctrl=np.asarray(gripper.close_ctrl(preshape), dtype=float),
            opening_cmd=gripper.opening(gripper.closed_qpos(preshape)),
            max_close=int(round(opts.close_time_max / opts.timestep)),
            min_close=int(round(_MIN_CLOSE_TIME / opts.timestep)),
            lift_speeds=np.diff(heights) / (_CHECK_EVERY * opts.timestep),
            hold_steps=int(round(opts.hold_time / opts.timestep)),
            grip_squeeze=grip_squeeze(
                float(scene.model.body_mass[scene.object_body]), opts.friction
            ),
            shake_speeds=scene.shake.lift_speeds(_CHECK_EVERY * opts.timestep),
        )
    return plan


def _run(
    scene: Scene, pos_world_tcp: np.ndarray, quat_world_tcp: np.ndarray, preshape: str
) -> TrialResult:
    """Place the open gripper, close, lift and hold; the trial's result."""
    collision = open_gripper_collision(scene, pos_world_tcp, quat_world_tcp, preshape)
    if collision is not None:
        return collision_result(collision)
    closed = _close(scene, preshape)
    if len(closed.contacts.finger) == 0:
        return TrialResult(
            "failure_missed",
            reason="no finger touches the object after closing",
            sim_time=scene.data.time,
            steps=closed.steps,
            **closed.measured,
        )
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

    plan = _trial_plan(scene, preshape)
    start_obj = v.object_qpos[:3].copy()
    v.ctrl[scene.actuators] = plan.close_ctrl
    joint_dof = scene.joint_dof
    steps = 0
    while steps < plan.max_close:
        mujoco.mj_step(m, d, _CHECK_EVERY)
        steps += _CHECK_EVERY
        speed = _check_speed(v)
        if steps >= plan.min_close and largest(speed[joint_dof]) < _STOP_SPEED:
            break
    _check_physics(v)
    sank = fingers_sank_through(scene, v)
    if sank is not None:
        raise _SimFailure(
            f"two fingers sank {sank[0] * 1000:.1f} mm into {sank[1] * 1000:.1f} mm of the "
            "object between them at the end of closing: the soft contacts could not carry "
            "the squeeze of this light or thin object"
        )
    disp_close = norm(v.object_qpos[:3] - start_obj)
    opening = scene.gripper.opening(v.qpos[scene.joint_qpos])
    pos_now, rot_now = _object_pose(v, scene.com_obj)
    contacts = finger_contacts(scene, v, pos_now, rot_now)
    measured = dict(
        **visual_metrics(scene, contacts, pos_now, rot_now),
        contact_pos=contacts.pos_obj,
        contact_normal=contacts.normal_obj,
        contact_force=contacts.force,
        contact_finger=contacts.finger,
        finger_opening_cmd=plan.opening_cmd,
        finger_opening=opening,
        disp_close=disp_close,
    )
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
    _CHECK_EVERY steps) and watch the object: a failure_dropped result (``reason(drift)``) as
    soon as its centre of mass has moved more than ``limit`` m relative to the TCP since
    ``rel0`` (3 floats, TCP frame); None if it stayed. ``steps`` were taken before. Raises
    _SimFailure."""
    m, d, lift_actuator = scene.model, scene.data, scene.lift_actuator
    for k, speed in enumerate(speeds.tolist()):
        v.ctrl[lift_actuator] = speed
        mujoco.mj_step(m, d, _CHECK_EVERY)
        _check_speed(v)
        drift = math.dist(_object_in_tcp(v).tolist(), rel0)
        if drift > limit:
            return TrialResult(
                "failure_dropped",
                reason=reason(drift),
                sim_time=d.time,
                steps=steps + (k + 1) * _CHECK_EVERY,
                disp_lift=drift,
                **base,
            )
    v.ctrl[lift_actuator] = 0.0
    return None


def _left_behind(drift: float) -> str:
    return "object left behind during the lift"


def _shaken_off(drift: float) -> str:
    return f"dropped while shaking: moved {drift * 1000:.0f} mm relative to the gripper"


def _lift_and_hold(scene: Scene, closed: _Closed) -> TrialResult:
    """Lift along world +z on a minimum-jerk profile (chunk by chunk, see _trial_plan), hold,
    and judge. Raises _SimFailure."""
    m, d, opts = scene.model, scene.data, scene.options
    v, plan, steps, base = trial_views(scene), closed.plan, closed.steps, closed.measured
    rel0 = _object_in_tcp(v)
    rel0_list = rel0.tolist()  # math.dist reads floats, faster from a list than from an array
    # The lift allows twice the drop tolerance (the grip settles as it accelerates); the shake
    # (Shake, after the hold; none by default) the tolerance itself.
    dropped = _move_watching(scene, v, plan.lift_speeds, rel0_list, 2 * opts.drop_tolerance,
                             steps, base, _left_behind)  # fmt: skip
    if dropped is not None:
        return dropped
    mujoco.mj_step(m, d, plan.hold_steps)
    steps += len(plan.lift_speeds) * _CHECK_EVERY + plan.hold_steps
    _check_physics(v)
    if len(plan.shake_speeds):
        dropped = _move_watching(scene, v, plan.shake_speeds, rel0_list, opts.drop_tolerance,
                                 steps, base, _shaken_off)  # fmt: skip
        if dropped is not None:
            return dropped
        steps += len(plan.shake_speeds) * _CHECK_EVERY
        _check_physics(v)
    disp_lift = norm(_object_in_tcp(v) - rel0)
    held = finger_contacts(scene, v, *_object_pose(v, scene.com_obj)).finger
    n_touching = len(set(held.tolist()))
    if (
        n_touching >= min(scene.gripper.min_contact_fingers, scene.n_fingers)
        and disp_lift < opts.drop_tolerance
    ):
        contacts = closed.contacts
        pressed = squeeze(contacts.normal_obj, contacts.force, contacts.finger)
        needed = plan.grip_squeeze
        if pressed >= needed:
            return TrialResult("success", sim_time=d.time, steps=steps, disp_lift=disp_lift, **base)
        reason = (
            f"held, but squeezed with {pressed:.2f} N after closing (a grip needs "
            f"{needed:.2f} N): hooked, wedged or caged"
        )
        return TrialResult(
            "caged", reason=reason, sim_time=d.time, steps=steps, disp_lift=disp_lift, **base
        )
    reason = (
        f"object moved {disp_lift * 1000:.0f} mm relative to the gripper"
        if disp_lift >= opts.drop_tolerance
        else f"only {n_touching} finger(s) touch the object after the lift"
    )
    return TrialResult(
        "failure_dropped",
        reason=reason,
        sim_time=d.time,
        steps=steps,
        disp_lift=disp_lift,
        **base,
    )

"""One grasp trial in a compiled scene: collision filter, close, lift, hold, classify.

The trial ends as soon as its outcome is decided (nothing touched after closing → no lift;
object left behind during the lift → stop), because the cheapest MuJoCo step is the one not
taken. MuJoCo problems (warnings, NaN, divergence) become a ``sim_failure`` outcome with a
reason; a trial never raises for them. Everything recorded is in the object frame.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import mujoco
import numpy as np

from grasplens.geometry.se3 import SE3, quat_multiply, rotate
from grasplens.outcomes import OUTCOMES
from grasplens.quality.visual import finger_centroids, visual_quality
from grasplens.sim.scene import PAIR_GRIPPER_ENV, PAIR_GRIPPER_OBJECT, Scene

__all__ = [
    "OUTCOMES",
    "TrialResult",
    "close_grasp",
    "collision_result",
    "initial_qpos",
    "minimum_jerk",
    "open_gripper_collision",
    "run_trial",
    "run_trial_world",
    "tcp_in_world",
]


_CHECK_EVERY = 10  # steps between checks of the stop conditions
_STOP_SPEED = 0.005  # m/s (or rad/s): fingers slower than this have stopped
_MIN_CLOSE_TIME = 0.05  # s: let the actuator build up before judging that fingers stopped
_DIVERGED_SPEED = 50.0  # m/s: faster than anything a grasp does
_BADQACC = int(mujoco.mjtWarning.mjWARN_BADQACC)
_ELLIPTIC = int(mujoco.mjtCone.mjCONE_ELLIPTIC)
_COLLISION_REASONS = {
    "object_collision": "open gripper overlaps the object",
    "collision": "open gripper overlaps the environment",
}
_NO_POINTS = np.zeros((0, 3))
_NO_VALUES = np.zeros(0)
_NO_FINGERS = np.zeros(0, dtype=np.int16)
for _empty in (_NO_POINTS, _NO_VALUES, _NO_FINGERS):
    _empty.flags.writeable = False  # shared by every result without contacts


def minimum_jerk(s: np.ndarray | float) -> np.ndarray | float:
    """Minimum-jerk profile 10s³ - 15s⁴ + 6s⁵ of normalised time s in [0, 1] (0 → 0, 1 → 1)."""
    s = np.clip(s, 0.0, 1.0)
    return s**3 * (10 - 15 * s + 6 * s**2)


@dataclass
class TrialResult:
    """The outcome of one hypothesis in one context, and what was measured on the way.

    contact_pos, contact_normal : (c, 3) float, object frame (m; unit, from finger into object).
    contact_force : (c,) float, N, normal force. contact_finger : (c,) int, finger index.
    """

    outcome: str
    reason: str | None = None
    contact_pos: np.ndarray = field(default_factory=lambda: _NO_POINTS)
    contact_normal: np.ndarray = field(default_factory=lambda: _NO_POINTS)
    contact_force: np.ndarray = field(default_factory=lambda: _NO_VALUES)
    contact_finger: np.ndarray = field(default_factory=lambda: _NO_FINGERS)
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


class _SimFailure(Exception):
    """Internal: the physics went wrong; becomes a sim_failure outcome."""


def _check_physics(scene: Scene) -> None:
    """Raise _SimFailure on any MuJoCo warning, non-finite state or runaway speed."""
    d = scene.data
    counts = d.warning.number
    if counts.any():
        names = [mujoco.mjtWarning(i).name for i in np.flatnonzero(counts)]
        raise _SimFailure("MuJoCo warning: " + ", ".join(names))
    if not (np.isfinite(d.qpos).all() and np.isfinite(d.qvel).all()):
        raise _SimFailure("NaN or infinite state")
    _check_speed(scene)


def _live_views(scene: Scene) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(qvel, warning counts, a buffer like qvel): views into MjData that stay valid, fetched
    once per scene, and scratch space for the per-chunk check."""
    views = scene.extra.get("live_views")
    if views is None:
        d = scene.data
        views = scene.extra["live_views"] = (d.qvel, d.warning.number, np.empty_like(d.qvel))
    return views


def _check_speed(scene: Scene) -> np.ndarray:
    """The cheap check run every few steps (returns |qvel|, valid until the next call); the
    full one ends each phase.

    MuJoCo resets the state itself on a bad acceleration (and counts a BADQACC warning), so a
    blow-up shows here as that warning or as a runaway speed, never as NaN that persists.
    """
    qvel, warnings, scratch = _live_views(scene)
    if warnings[_BADQACC]:
        raise _SimFailure("MuJoCo warning: mjWARN_BADQACC (unstable simulation, state reset)")
    speed = np.abs(qvel, out=scratch)
    top = speed.max()
    if top > _DIVERGED_SPEED:
        raise _SimFailure(f"diverged: speed {top:.3g} > {_DIVERGED_SPEED}")
    return speed


def _penetrations(scene: Scene) -> tuple[bool, bool]:
    """(gripper overlaps object, gripper overlaps environment) in the current configuration."""
    d = scene.data
    n = d.ncon
    if n == 0:
        return False, False
    contact = d.contact
    deep = contact.dist[:n] < -scene.options.collision_tolerance
    if not deep.any():
        return False, False
    geom = contact.geom[:n][deep]
    worst = scene.pair_kind[geom[:, 0], geom[:, 1]].max()
    return bool(worst == PAIR_GRIPPER_OBJECT), bool(worst == PAIR_GRIPPER_ENV)


def initial_qpos(scene: Scene, preshape: str) -> np.ndarray:
    """qpos of a trial's start: object in its context pose, gripper open, lift at 0.

    Cached per preshape in the scene and shared by every trial, so it is read-only.
    """
    key = ("qpos0", preshape)
    if key not in scene.extra:
        qpos = scene.model.qpos0.copy()
        oq = scene.object_qpos
        qpos[oq : oq + 3] = scene.pose_world_obj.pos
        qpos[oq + 3 : oq + 7] = scene.pose_world_obj.quat
        qpos[scene.joint_qpos] = scene.gripper.open_qpos(preshape)
        qpos.flags.writeable = False
        scene.extra[key] = qpos
    return scene.extra[key]


def _finger_contacts(scene: Scene, pos_obj: np.ndarray, rot_obj: np.ndarray):
    """Contacts between finger geoms and the object, in the object frame.

    pos_obj, rot_obj : the object's world position (3,) and rotation matrix (3, 3).
    Returns (positions, normals, normal forces, finger indices); also the world positions.
    """
    m, d = scene.model, scene.data
    n = d.ncon
    if n == 0:
        return _NO_POINTS, _NO_POINTS, _NO_VALUES, _NO_FINGERS, _NO_POINTS
    geom = d.contact.geom[:n]
    finger = scene.geom_finger[geom]
    role = scene.geom_role[geom]
    first = (finger[:, 0] >= 0) & (role[:, 1] == 0)  # geom1 is the finger, geom2 the object
    chosen = np.flatnonzero(first | ((finger[:, 1] >= 0) & (role[:, 0] == 0)))
    if len(chosen) == 0:
        return _NO_POINTS, _NO_POINTS, _NO_VALUES, _NO_FINGERS, _NO_POINTS
    if m.opt.cone == _ELLIPTIC:
        # With elliptic cones a contact's first constraint row is its normal force, which is
        # what mj_contactForce copies out (a contact outside the constraints has none).
        address = d.contact.efc_address[chosen]
        force = np.where(address >= 0, d.efc_force[np.maximum(address, 0)], 0.0)
    else:
        force = np.empty(len(chosen))
        wrench = np.zeros(6)
        for k, i in enumerate(chosen):
            mujoco.mj_contactForce(m, d, int(i), wrench)
            force[k] = wrench[0]
    first = first[chosen]
    # The contact frame's normal points from geom1 to geom2; ours from the finger into the object.
    normal = d.contact.frame[chosen, :3] * np.where(first, 1.0, -1.0)[:, None]
    pos_world = d.contact.pos[chosen]
    fingers = np.where(first, finger[chosen, 0], finger[chosen, 1]).astype(np.int16)
    # Row vectors: v @ R is R^T v, world → object frame.
    return (pos_world - pos_obj) @ rot_obj, normal @ rot_obj, force, fingers, pos_world


def _visual_metrics(scene: Scene, contacts, pos_obj: np.ndarray, rot_obj: np.ndarray) -> dict:
    """Q1-Q3 of the grasp after closing, as a camera under a clear table would see it.

    One point per finger (the force-weighted centroid of its contacts), the object's centre of
    mass and outline (its convex-hull vertices: the farthest outline point from the centre of
    mass, which Q2 needs, is always one of them), all projected on the world x-y plane.
    """
    _, _, force, finger, pos_world = contacts
    if len(force) == 0:
        return {}
    points = finger_centroids(pos_world[:, :2], force, finger)
    com = scene.data.xipos[scene.object_body][:2]
    outline = (scene.hull_obj @ rot_obj.T + pos_obj)[:, :2]
    quality = visual_quality(points, com, outline)
    return {"q1": quality.q1, "q2": quality.q2, "q3": quality.q3}


def _object_pose(scene: Scene) -> tuple[np.ndarray, np.ndarray]:
    """The object's world position (3,) and rotation matrix (3, 3), from its free joint."""
    q = scene.data.qpos[scene.object_qpos : scene.object_qpos + 7]
    rot = np.empty(9)
    mujoco.mju_quat2Mat(rot, q[3:])
    return q[:3].copy(), rot.reshape(3, 3)


def _object_in_tcp(scene: Scene) -> np.ndarray:
    """Object origin expressed in the TCP frame (m)."""
    d = scene.data
    rot = d.xmat[scene.tcp_body].reshape(3, 3)
    return rot.T @ (d.qpos[scene.object_qpos : scene.object_qpos + 3] - d.xpos[scene.tcp_body])


def run_trial(scene: Scene, pose_obj_tcp: SE3, preshape: str) -> TrialResult:
    """Try one grasp hypothesis: TCP pose in the object frame, gripper preshape.

    The pose reaches the world exactly as in a batch (:func:`tcp_in_world`), so a stored
    hypothesis replays its stored trial.
    """
    return run_trial_world(
        scene, *tcp_in_world(scene, pose_obj_tcp.pos, pose_obj_tcp.quat), preshape
    )


def tcp_in_world(
    scene: Scene, pos_obj_tcp: np.ndarray, quat_obj_tcp: np.ndarray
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
    m, d = scene.model, scene.data
    m.body_pos[scene.tcp_body] = pos_world_tcp
    m.body_quat[scene.tcp_body] = quat_world_tcp
    d.qpos[:] = initial_qpos(scene, preshape)
    mujoco.mj_kinematics(m, d)
    mujoco.mj_collision(m, d)
    hits_object, hits_env = _penetrations(scene)
    if hits_object:
        return "object_collision"
    return "collision" if hits_env else None


def collision_result(outcome: str) -> TrialResult:
    """The result of a hypothesis rejected before dynamics ("object_collision" or "collision")."""
    return TrialResult(outcome, reason=_COLLISION_REASONS[outcome])


def close_grasp(scene: Scene, pose_obj_tcp: SE3, preshape: str) -> str | None:
    """Place the open gripper and close it, and stop there: the scene is left in the state a
    trial lifts from (for pictures of the grasp). Returns the collision outcome, or None.
    """
    pos_world, quat_world = tcp_in_world(scene, pose_obj_tcp.pos, pose_obj_tcp.quat)
    try:
        result = _run(scene, pos_world, quat_world, preshape, False)
    except _SimFailure:
        return "sim_failure"
    return result.outcome if result.outcome in ("collision", "object_collision") else None


@dataclass(frozen=True)
class _Plan:
    """What every trial of one (scene, preshape) does the same way, worked out once."""

    close_ctrl: np.ndarray  # ctrl of the gripper's actuators while closing
    opening_cmd: float  # finger opening the closing target asks for, m
    max_close: int  # steps
    min_close: int  # steps before fingers may count as stopped
    lift_speeds: np.ndarray  # (chunks,) lift actuator ctrl of each chunk of the lift, m/s
    hold_steps: int


def _plan(scene: Scene, preshape: str) -> _Plan:
    key = ("plan", preshape)
    plan = scene.extra.get(key)
    if plan is None:
        opts, gripper = scene.options, scene.gripper
        # The lift actuator integrates its ctrl (a speed): holding each chunk's mean speed of
        # the minimum-jerk profile puts the target exactly on the profile at every chunk's end.
        chunks = max(1, int(round(opts.lift_time / opts.timestep)) // _CHECK_EVERY)
        heights = scene.context.lift_height * minimum_jerk(np.arange(chunks + 1) / chunks)
        plan = scene.extra[key] = _Plan(
            close_ctrl=np.asarray(gripper.close_ctrl(preshape), dtype=float),
            opening_cmd=gripper.opening(gripper.closed_qpos(preshape)),
            max_close=int(round(opts.close_time_max / opts.timestep)),
            min_close=int(round(_MIN_CLOSE_TIME / opts.timestep)),
            lift_speeds=np.diff(heights) / (_CHECK_EVERY * opts.timestep),
            hold_steps=int(round(opts.hold_time / opts.timestep)),
        )
    return plan


def _run(
    scene: Scene,
    pos_world_tcp: np.ndarray,
    quat_world_tcp: np.ndarray,
    preshape: str,
    lift: bool = True,
) -> TrialResult:
    m, d, opts, gripper = scene.model, scene.data, scene.options, scene.gripper
    collision = open_gripper_collision(scene, pos_world_tcp, quat_world_tcp, preshape)
    if collision is not None:
        return collision_result(collision)

    qpos0 = initial_qpos(scene, preshape)
    mujoco.mj_resetData(m, d)
    d.qpos[:] = qpos0
    oq = scene.object_qpos

    # Close until the fingers stop (or time runs out).
    plan = _plan(scene, preshape)
    start_obj = d.qpos[oq : oq + 3].copy()
    d.ctrl[scene.actuators] = plan.close_ctrl
    steps = 0
    while steps < plan.max_close:
        mujoco.mj_step(m, d, _CHECK_EVERY)
        steps += _CHECK_EVERY
        speed = _check_speed(scene)
        if steps >= plan.min_close and speed[scene.joint_dof].max() < _STOP_SPEED:
            break
    _check_physics(scene)
    disp_close = float(np.linalg.norm(d.qpos[oq : oq + 3] - start_obj))
    qpos_closed = d.qpos[scene.joint_qpos]
    opening = gripper.opening(qpos_closed)
    pos_now, rot_now = _object_pose(scene)
    contacts = _finger_contacts(scene, pos_now, rot_now)
    base = dict(
        **_visual_metrics(scene, contacts, pos_now, rot_now),
        contact_pos=contacts[0],
        contact_normal=contacts[1],
        contact_force=contacts[2],
        contact_finger=contacts[3],
        finger_opening_cmd=plan.opening_cmd,
        finger_opening=opening,
        disp_close=disp_close,
    )
    if not lift:
        return TrialResult("closed", sim_time=d.time, steps=steps, **base)
    if len(contacts[3]) == 0:
        return TrialResult(
            "failure_missed",
            reason="no finger touches the object after closing",
            sim_time=d.time,
            steps=steps,
            **base,
        )

    # Lift along world +z on a minimum-jerk profile (chunk by chunk, see _plan), then hold.
    rel0 = _object_in_tcp(scene)
    lift_actuator = scene.lift_actuator
    for k, speed in enumerate(plan.lift_speeds.tolist()):
        d.ctrl[lift_actuator] = speed
        mujoco.mj_step(m, d, _CHECK_EVERY)
        _check_speed(scene)
        drift = math.dist(_object_in_tcp(scene), rel0)
        if drift > 2 * opts.drop_tolerance:
            return TrialResult(
                "failure_dropped",
                reason="object left behind during the lift",
                sim_time=d.time,
                steps=steps + (k + 1) * _CHECK_EVERY,
                disp_lift=drift,
                **base,
            )
    d.ctrl[lift_actuator] = 0.0
    mujoco.mj_step(m, d, plan.hold_steps)
    steps += len(plan.lift_speeds) * _CHECK_EVERY + plan.hold_steps
    _check_physics(scene)
    disp_lift = float(np.linalg.norm(_object_in_tcp(scene) - rel0))
    held = _finger_contacts(scene, *_object_pose(scene))[3]
    n_touching = len(set(held.tolist()))
    base["disp_lift"] = disp_lift
    if (
        n_touching >= min(gripper.min_contact_fingers, scene.n_fingers)
        and disp_lift < opts.drop_tolerance
    ):
        return TrialResult("success", sim_time=d.time, steps=steps, **base)
    reason = (
        f"object moved {disp_lift * 1000:.0f} mm relative to the gripper"
        if disp_lift >= opts.drop_tolerance
        else f"only {n_touching} finger(s) touch the object after the lift"
    )
    return TrialResult("failure_dropped", reason=reason, sim_time=d.time, steps=steps, **base)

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
from typing import Any, NamedTuple

import mujoco
import numpy as np
from numpy.typing import ArrayLike

from grasplens._small_arrays import all_, any_, largest, norm
from grasplens.geometry.se3 import SE3, quat_multiply, rotate
from grasplens.outcomes import OUTCOMES
from grasplens.quality.visual import finger_centroids_unchecked, visual_quality_unchecked
from grasplens.sim.grip import grip_squeeze, squeeze
from grasplens.sim.scene import (
    PAIR_GRIPPER_ENV,
    PAIR_GRIPPER_OBJECT,
    PAIR_OTHER,
    GeomRole,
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
_OPPOSED = -0.5  # cosine: contact normals more than 120° apart push against each other
# Two fingers that sank through more than this share of the object between them have all but
# met inside it (seen: 0.95 to 1.01 on light spheres; grips of solid objects stay under 0.6).
SUNK_SHARE_LIMIT = 0.75
_BADQACC = int(mujoco.mjtWarning.mjWARN_BADQACC)
_ELLIPTIC = int(mujoco.mjtCone.mjCONE_ELLIPTIC)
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

    @property
    def n_contacts(self) -> int:
        """Finger-object contacts after closing (the length of each contact array)."""
        return len(self.contact_force)


class _SimFailure(Exception):
    """Internal: the physics went wrong; becomes a sim_failure outcome."""


def _finger_pairs(geom_finger: np.ndarray, geom_role: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(ngeom, ngeom) lookups of a contact (geom1, geom2) between a finger and the object:
    sign +1.0 when geom1 is the finger's geom and geom2 the object's, -1.0 the other way round,
    0.0 for any other pair; and the finger's index (-1 for other pairs)."""
    f1, f2 = geom_finger[:, None], geom_finger[None, :]
    first = (f1 >= 0) & (geom_role[None, :] == GeomRole.OBJECT)
    second = ~first & (f2 >= 0) & (geom_role[:, None] == GeomRole.OBJECT)
    sign = np.where(first, 1.0, np.where(second, -1.0, 0.0))
    finger = np.where(first, f1, np.where(second, f2, -1)).astype(np.int16)
    return sign, finger


def _views(scene: Scene) -> TrialViews:
    """The scene's TrialViews, made at its first trial (again if its MjData was replaced)."""
    views = scene.cache.views
    if views is None or views.data is not scene.data:
        m, d = scene.model, scene.data
        oq, tcp = scene.object_qpos, scene.tcp_body
        pair_sign, pair_finger = _finger_pairs(scene.geom_finger, scene.geom_role)
        views = scene.cache.views = TrialViews(
            data=d,
            qpos=d.qpos,
            qvel=d.qvel,
            ctrl=d.ctrl,
            warnings=d.warning.number,
            speed=np.empty_like(d.qvel),
            object_qpos=d.qpos[oq : oq + 7],
            tcp_pos=d.xpos[tcp],
            tcp_rot_t=d.xmat[tcp].reshape(3, 3).T,
            tcp_body_pos=m.body_pos[tcp],
            tcp_body_quat=m.body_quat[tcp],
            pair_sign=pair_sign,
            pair_finger=pair_finger,
        )
    return views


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


class _FingerContacts(NamedTuple):
    """The c contacts between finger geoms and the object at one instant."""

    pos_obj: np.ndarray  # (c, 3) float, m, object frame
    normal_obj: np.ndarray  # (c, 3) float, unit, object frame, from the finger into the object
    force: np.ndarray  # (c,) float, N, normal force
    finger: np.ndarray  # (c,) int16, finger index
    pos_world: np.ndarray  # (c, 3) float, m, world frame


_NO_CONTACTS = _FingerContacts(_NO_POINTS, _NO_POINTS, _NO_VALUES, _NO_FINGERS, _NO_POINTS)


def _finger_contacts(
    scene: Scene, v: TrialViews, pos_obj: np.ndarray, rot_obj: np.ndarray
) -> _FingerContacts:
    """Contacts between finger geoms and the object, in the object frame (and the world's).

    pos_obj, rot_obj : the object's world position (3,) and rotation matrix (3, 3).
    """
    m, d = scene.model, scene.data
    if d.ncon == 0:
        return _NO_CONTACTS
    contact = d.contact  # a new wrapper at each access: read once
    geom1, geom2 = contact.geom.T
    sign = v.pair_sign[geom1, geom2]
    (chosen,) = sign.nonzero()
    if len(chosen) == 0:
        return _NO_CONTACTS
    if m.opt.cone == _ELLIPTIC:
        # With elliptic cones a contact's first constraint row is its normal force, which is
        # what mj_contactForce copies out (a contact outside the constraints has none).
        address = contact.efc_address[chosen]
        force = np.where(address >= 0, d.efc_force[np.maximum(address, 0)], 0.0)
    else:
        force = np.empty(len(chosen))
        wrench = np.zeros(6)
        for k, i in enumerate(chosen):
            mujoco.mj_contactForce(m, d, int(i), wrench)
            force[k] = wrench[0]
    # The contact frame's normal points from geom1 to geom2; ours from the finger into the object.
    normal = contact.frame[chosen, :3] * sign[chosen, None]
    pos_world = contact.pos[chosen]
    fingers = v.pair_finger[geom1[chosen], geom2[chosen]]
    # Row vectors: v @ R is R^T v, world → object frame.
    return _FingerContacts(
        (pos_world - pos_obj) @ rot_obj, normal @ rot_obj, force, fingers, pos_world
    )


def fingers_sank_through(scene: Scene, v: TrialViews | None = None) -> tuple[float, float] | None:
    """Whether two fingers sank through most of the object between them (passed through it).

    MuJoCo's contacts are soft, and their stiffness in newtons per metre scales with the mass
    they push: a squeeze far above a light or thin object's weight sinks the fingers into it,
    up to meeting inside (the jaw's pads 4 mm deep in an 8 mm sphere, from both sides). Such an
    object is held by the overlap, not by its surface. For every two contacts k, l on different
    fingers whose normals oppose (more than 120° apart) and that face each other (l's surface
    point within 45° of k's normal from k's), the object's thickness between them is taken
    along k's normal, from one object surface to the other (the contact point lies half-way
    between the finger's and the object's surface, so each surface is half a penetration depth
    away from it). Returns (depth the two fingers sank, that thickness), m, for the pair that
    sank through the largest share, when that share is above :data:`SUNK_SHARE_LIMIT`, else
    None. Such a trial is a ``sim_failure``.
    """
    d = scene.data
    if d.ncon < 2:
        return None
    v = v or _views(scene)
    contact = d.contact  # a new wrapper at each access: read once
    geom1, geom2 = contact.geom.T
    sign = v.pair_sign[geom1, geom2]
    (chosen,) = sign.nonzero()
    if len(chosen) < 2:
        return None
    finger = v.pair_finger[geom1[chosen], geom2[chosen]]
    normal = contact.frame[chosen, :3] * sign[chosen, None]  # from the finger into the object
    opposed = (normal @ normal.T < _OPPOSED) & (finger[:, None] != finger[None, :])
    if not opposed.any():
        return None
    depth = np.maximum(-contact.dist[chosen], 0.0)
    # The object's surface at contact k, and the thickness from k's surface to l's along k's
    # normal: thickness[k, l]; the two fingers sank depth[k] + depth[l] into it.
    surface = contact.pos[chosen] - normal * (depth / 2)[:, None]
    between = surface[None, :, :] - surface[:, None, :]  # [k, l]: from k's surface to l's
    thickness = np.einsum("kli,ki->kl", between, normal)
    lateral = np.sqrt(np.maximum(np.einsum("kli,kli->kl", between, between) - thickness**2, 0))
    # Only contacts that face each other across the object (within 45° of k's push): a pinch
    # of a thin wall by pads at an angle has contacts side by side, not through the wall.
    facing = opposed & (lateral <= thickness)
    sunk = depth[:, None] + depth[None, :]
    share = np.where(facing, sunk / np.maximum(thickness, 1e-12), 0.0)
    worst = np.unravel_index(int(np.argmax(share)), share.shape)
    if share[worst] <= SUNK_SHARE_LIMIT:
        return None
    return float(sunk[worst]), float(max(thickness[worst], 0.0))


def _visual_metrics(
    scene: Scene, contacts: _FingerContacts, pos_obj: np.ndarray, rot_obj: np.ndarray
) -> dict[str, float]:
    """Q1-Q3 of the grasp after closing, as a camera under a clear table would see it.

    One point per finger (the force-weighted centroid of its contacts), the object's centre of
    mass and outline (its convex-hull vertices: the farthest outline point from the centre of
    mass, which Q2 needs, is always one of them), all projected on the world x-y plane.
    """
    if len(contacts.force) == 0:
        return {}
    # The arrays are the trial's own, well formed: skip the public functions' validation.
    points = finger_centroids_unchecked(contacts.pos_world[:, :2], contacts.force, contacts.finger)
    com = scene.data.xipos[scene.object_body][:2]
    outline = (scene.hull_obj @ rot_obj.T + pos_obj)[:, :2]
    quality = visual_quality_unchecked(points, com, outline)
    return {"q1": quality.q1, "q2": quality.q2, "q3": quality.q3}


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
    m, d, v = scene.model, scene.data, _views(scene)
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
    contacts: _FingerContacts  # finger-object contacts after closing
    measured: dict[str, Any]  # TrialResult attributes measured up to here, by name


def _close(scene: Scene, preshape: str) -> _Closed:
    """Reset the trial and close the fingers until they stop (or time runs out).

    The open gripper must already be placed, without collision, by
    :func:`open_gripper_collision`. Raises _SimFailure.
    """
    m, d = scene.model, scene.data
    v = _views(scene)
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
    contacts = _finger_contacts(scene, v, pos_now, rot_now)
    measured = dict(
        **_visual_metrics(scene, contacts, pos_now, rot_now),
        contact_pos=contacts.pos_obj,
        contact_normal=contacts.normal_obj,
        contact_force=contacts.force,
        contact_finger=contacts.finger,
        finger_opening_cmd=plan.opening_cmd,
        finger_opening=opening,
        disp_close=disp_close,
    )
    return _Closed(plan, steps, contacts, measured)


def _lift_and_hold(scene: Scene, closed: _Closed) -> TrialResult:
    """Lift along world +z on a minimum-jerk profile (chunk by chunk, see _trial_plan), hold,
    and judge. Raises _SimFailure."""
    m, d, opts = scene.model, scene.data, scene.options
    v, plan, steps, base = _views(scene), closed.plan, closed.steps, closed.measured
    rel0 = _object_in_tcp(v)
    rel0_list = rel0.tolist()  # math.dist reads floats, faster from a list than from an array
    lift_actuator, drop_limit = scene.lift_actuator, 2 * opts.drop_tolerance
    for k, speed in enumerate(plan.lift_speeds.tolist()):
        v.ctrl[lift_actuator] = speed
        mujoco.mj_step(m, d, _CHECK_EVERY)
        _check_speed(v)
        drift = math.dist(_object_in_tcp(v).tolist(), rel0_list)
        if drift > drop_limit:
            return TrialResult(
                "failure_dropped",
                reason="object left behind during the lift",
                sim_time=d.time,
                steps=steps + (k + 1) * _CHECK_EVERY,
                disp_lift=drift,
                **base,
            )
    v.ctrl[lift_actuator] = 0.0
    mujoco.mj_step(m, d, plan.hold_steps)
    steps += len(plan.lift_speeds) * _CHECK_EVERY + plan.hold_steps
    _check_physics(v)
    disp_lift = norm(_object_in_tcp(v) - rel0)
    held = _finger_contacts(scene, v, *_object_pose(v, scene.com_obj)).finger
    n_touching = len(set(held.tolist()))
    if (
        n_touching >= min(scene.gripper.min_contact_fingers, scene.n_fingers)
        and disp_lift < opts.drop_tolerance
    ):
        contacts = closed.contacts
        pressed = squeeze(contacts.normal_obj, contacts.force, contacts.finger)
        needed = grip_squeeze(float(scene.model.body_mass[scene.object_body]), opts.friction)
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

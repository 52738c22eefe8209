"""The grasp trial's protocol, shared by every engine that runs it: its constants, the plan each
(scene, preshape) follows, the result record and the verdicts.

Two engines run the same protocol: MuJoCo on the CPU, one trial at a time
(:mod:`grasplens.sim.trial`), and MuJoCo Warp, many trials at once in parallel worlds
(:mod:`grasplens.sim.warp_trials`). They differ in how they step and read the physics; what a
trial does when (close until the fingers stop, lift on a minimum-jerk profile, hold, shake) and
how the outcome is judged from what was read is here, once, so the two cannot drift apart.
Nothing here steps a simulation.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from grasplens.outcomes import OUTCOMES
from grasplens.sim.contacts import (
    NO_FINGERS,
    NO_POINTS,
    NO_VALUES,
    FingerContacts,
    visual_metrics,
)
from grasplens.sim.grip import grip_squeeze, squeeze
from grasplens.sim.scene import Scene, free_joint_qpos
from grasplens.sim.scene_cache import TrialPlan

__all__ = [
    "CHECK_EVERY",
    "DIVERGED_SPEED",
    "OUTCOMES",
    "STOP_SPEED",
    "TRIAL_VERSION",
    "TrialResult",
    "closing_measures",
    "collision_result",
    "dropped_result",
    "failure_result",
    "hold_verdict",
    "initial_qpos",
    "left_behind",
    "minimum_jerk",
    "missed_result",
    "sank_reason",
    "shaken_off",
    "trial_plan",
]

#: The trial protocol's version, recorded in run.json: a database is not resumed with outcomes
#: judged another way. 2: hard joint limits, the 'caged' outcome, displacements of the centre of
#: mass, fingers that sank through the object give sim_failure.
TRIAL_VERSION = 2

CHECK_EVERY = 10  # steps between checks of the stop conditions
STOP_SPEED = 0.005  # m/s (or rad/s): fingers slower than this have stopped
MIN_CLOSE_TIME = 0.05  # s: let the actuator build up before judging that fingers stopped
DIVERGED_SPEED = 50.0  # m/s: faster than anything a grasp does
_COLLISION_REASONS = {
    "object_collision": "open gripper overlaps the object",
    "collision": "open gripper overlaps the environment",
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


def trial_plan(scene: Scene, preshape: str) -> TrialPlan:
    """The scene's TrialPlan of ``preshape``, worked out at its first trial."""
    plan = scene.cache.plans.get(preshape)
    if plan is None:
        opts, gripper = scene.options, scene.gripper
        # The lift actuator integrates its ctrl (a speed): holding each chunk's mean speed of
        # the minimum-jerk profile puts the target exactly on the profile at every chunk's end.
        chunks = max(1, int(round(opts.lift_time / opts.timestep)) // CHECK_EVERY)
        heights = scene.context.lift_height * minimum_jerk(np.arange(chunks + 1) / chunks)
        plan = scene.cache.plans[preshape] = TrialPlan(
            close_ctrl=np.asarray(gripper.close_ctrl(preshape), dtype=float),
            opening_cmd=gripper.opening(gripper.closed_qpos(preshape)),
            max_close=int(round(opts.close_time_max / opts.timestep)),
            min_close=int(round(MIN_CLOSE_TIME / opts.timestep)),
            lift_speeds=np.diff(heights) / (CHECK_EVERY * opts.timestep),
            hold_steps=int(round(opts.hold_time / opts.timestep)),
            grip_squeeze=grip_squeeze(
                float(scene.model.body_mass[scene.object_body]), opts.friction
            ),
            shake_speeds=scene.shake.lift_speeds(CHECK_EVERY * opts.timestep),
        )
    return plan


def closing_measures(
    scene: Scene,
    plan: TrialPlan,
    contacts: FingerContacts,
    pos_obj: np.ndarray,
    rot_obj: np.ndarray,
    opening: float,
    disp_close: float,
    com_world: np.ndarray | None = None,
) -> dict[str, Any]:
    """The TrialResult attributes measured at the end of closing, by name: the finger-object
    ``contacts``, Q1-Q3 (with the object's pose pos_obj (3,), rot_obj (3, 3) and its centre of
    mass com_world, see :func:`~grasplens.sim.contacts.visual_metrics`), the finger opening
    commanded and reached (m) and how far the object moved (m)."""
    return dict(
        **visual_metrics(scene, contacts, pos_obj, rot_obj, com_world),
        contact_pos=contacts.pos_obj,
        contact_normal=contacts.normal_obj,
        contact_force=contacts.force,
        contact_finger=contacts.finger,
        finger_opening_cmd=plan.opening_cmd,
        finger_opening=opening,
        disp_close=disp_close,
    )


def collision_result(outcome: str) -> TrialResult:
    """The result of a hypothesis rejected before dynamics ("object_collision" or "collision")."""
    return TrialResult(outcome, reason=_COLLISION_REASONS[outcome])


def failure_result(scene: Scene, reason: str, sim_time: float) -> TrialResult:
    """sim_failure: the physics went wrong ``sim_time`` s after the trial's reset."""
    return TrialResult(
        "sim_failure",
        reason=reason,
        sim_time=sim_time,
        steps=round(sim_time / scene.options.timestep),
    )


def sank_reason(sank: tuple[float, float]) -> str:
    """The sim_failure reason of two fingers that sank ``sank`` = (depth, thickness), m."""
    return (
        f"two fingers sank {sank[0] * 1000:.1f} mm into {sank[1] * 1000:.1f} mm of the "
        "object between them at the end of closing: the soft contacts could not carry "
        "the squeeze of this light or thin object"
    )


def missed_result(measured: dict[str, Any], sim_time: float, steps: int) -> TrialResult:
    """failure_missed: no finger touches the object after closing."""
    return TrialResult(
        "failure_missed",
        reason="no finger touches the object after closing",
        sim_time=sim_time,
        steps=steps,
        **measured,
    )


def left_behind(drift: float) -> str:
    return "object left behind during the lift"


def shaken_off(drift: float) -> str:
    return f"dropped while shaking: moved {drift * 1000:.0f} mm relative to the gripper"


def dropped_result(
    reason: str, sim_time: float, steps: int, drift: float, measured: dict[str, Any]
) -> TrialResult:
    """failure_dropped during a watched move (lift or shake): the object drifted ``drift`` m
    relative to the TCP."""
    return TrialResult(
        "failure_dropped",
        reason=reason,
        sim_time=sim_time,
        steps=steps,
        disp_lift=drift,
        **measured,
    )


def hold_verdict(
    scene: Scene,
    plan: TrialPlan,
    closed: FingerContacts,
    held_fingers: np.ndarray,
    disp_lift: float,
    measured: dict[str, Any],
    sim_time: float,
    steps: int,
) -> TrialResult:
    """The outcome of a trial that kept the object through the lift (and shake): success,
    caged or failure_dropped.

    closed : the finger contacts after closing; held_fingers : (c,) the fingers of the
    finger-object contacts after the hold; disp_lift : m, the object's motion relative to the
    TCP since the lift began; measured : the attributes measured after closing.
    """
    opts = scene.options
    n_touching = len(set(held_fingers.tolist()))
    if (
        n_touching >= min(scene.gripper.min_contact_fingers, scene.n_fingers)
        and disp_lift < opts.drop_tolerance
    ):
        pressed = squeeze(closed.normal_obj, closed.force, closed.finger)
        needed = plan.grip_squeeze
        if pressed >= needed:
            return TrialResult(
                "success", sim_time=sim_time, steps=steps, disp_lift=disp_lift, **measured
            )
        reason = (
            f"held, but squeezed with {pressed:.2f} N after closing (a grip needs "
            f"{needed:.2f} N): hooked, wedged or caged"
        )
        return TrialResult(
            "caged", reason=reason, sim_time=sim_time, steps=steps, disp_lift=disp_lift,
            **measured,
        )  # fmt: skip
    reason = (
        f"object moved {disp_lift * 1000:.0f} mm relative to the gripper"
        if disp_lift >= opts.drop_tolerance
        else f"only {n_touching} finger(s) touch the object after the lift"
    )
    return TrialResult(
        "failure_dropped",
        reason=reason,
        sim_time=sim_time,
        steps=steps,
        disp_lift=disp_lift,
        **measured,
    )

"""Executing one planned power grasp in the simulator, and the seed's success measure (seed 002).

:func:`plan_power_grasp` turns a candidate point and its outward surface normal (world frame, from
the perceived cloud) into a hand pose: palm z axis = -normal (the m orientations of
:func:`~grasplens.planning.kinematics.orientations` about it), the palm's face ``gap`` in front of
the point, and of the orientations the arm reaches without touching the table the one of highest
manipulability (:func:`~grasplens.planning.ik.solve_ik`). :func:`execute_grasp` then places the
three-finger hand there in a MuJoCo scene of the object on the table (``build_scene`` with the
``sdh`` hand), closes it in the power-grasp preshape ``ccyl`` and lifts (the simulator's trial,
:func:`~grasplens.sim.trial.run_trial`, unchanged: its lift test is the ground truth).

Standoff: the TCP of the hand lies ``tcp_height`` (112 mm) in front of the palm, so the TCP target
is ``point + (gap - tcp_height) * normal``. ``gap`` starts at :data:`GAPS`' first value (1 cm) and
steps back along the normal, a guarded approach such as a real arm's, while the open hand would
overlap the object (the scene's collision check of the open preshape, before any dynamics); the
open ccyl fingers splay outwards, so a flat top face needs a few centimetres more than a side.

Success measure (the paper's): ``deviation = ‖q_cmd - q_reached‖₂`` over the hand's 8 joints
(rad), q_cmd the preshape's closing target ``gripper.closed_qpos("ccyl")`` and q_reached the
joints' positions when closing has stopped; ``measure = deviation / n_region`` (rad per point),
n_region the number of cloud points of the region the grasp point was taken from. Fingers that
close on nothing reach their target (deviation ~ 0); fingers stopped by the object deviate. The
learning target :attr:`ExecutionResult.score` is the lift test (1.0 success, 0.0 otherwise): the
measure says that the fingers met something, not that they hold it (a hand closing on a corner or
on the table edge deviates too), and its division by the region size makes its scale depend on
the camera's resolution. Not here: perception, candidates, the learning loop
(:mod:`grasplens.planning.session`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from grasplens.geometry.se3 import SE3, matrix_to_quat
from grasplens.planning.arm import ArmModel
from grasplens.planning.ik import IKOptions, solve_ik
from grasplens.planning.kinematics import (
    PlanningError,
    manipulability,
    orientations,
    tcp_jacobian,
)
from grasplens.sim.scene import Scene
from grasplens.sim.trial import TrialResult, close_grasp, open_gripper_collision, run_trial

__all__ = [
    "GAPS",
    "POWER_PRESHAPE",
    "ExecutionResult",
    "PowerGraspPose",
    "execute_grasp",
    "plan_power_grasp",
]

#: The three-finger hand's power grasp (seed 001's cylindrical preshape).
POWER_PRESHAPE = "ccyl"
#: m: palm-to-surface gaps of the guarded approach, tried in order until the open hand is clear.
GAPS: tuple[float, ...] = (0.01, 0.02, 0.03, 0.04, 0.05, 0.06)


@dataclass(frozen=True)
class PowerGraspPose:
    """A reachable hand pose for a candidate point.

    point, normal : (3,) float, world, m / unit: the candidate and its outward normal.
    pose_world_tcp : the TCP pose (m, world). gap : m, palm face to the point along the normal.
    joints : (7,) float, rad, the arm's configuration. manipulability : translational Yoshikawa
    measure at ``joints`` (m³). orientation : k of the rotation 2 pi k / m about the normal.
    """

    point: np.ndarray = field(compare=False)
    normal: np.ndarray = field(compare=False)
    pose_world_tcp: SE3
    gap: float
    joints: np.ndarray = field(compare=False)
    manipulability: float
    orientation: int


@dataclass(frozen=True, eq=False)
class ExecutionResult:
    """What executing one grasp gave.

    outcome : the trial's outcome (``success``, ``failure_missed``, ``failure_dropped``,
    ``caged``, ``object_collision``, ``collision``, ``sim_failure``). lifted : outcome ==
    "success". deviation : rad, ‖q_cmd - q_reached‖₂ after closing (NaN when the hand was not
    closed). measure : deviation / n_region (rad per point). n_region : points of the grasp's
    region. joints_commanded, joints_reached : (8,) float, rad, the hand's joints in
    ``GripperBuild.joints`` order (reached: NaN when not closed). reason : why it failed, None on
    success. trial : the simulator's full result.
    """

    outcome: str
    lifted: bool
    deviation: float
    measure: float
    n_region: int
    joints_commanded: np.ndarray
    joints_reached: np.ndarray
    reason: str | None
    trial: TrialResult

    @property
    def score(self) -> float:
        """The learning target in [0, 1]: 1.0 when the object was lifted and held, else 0.0."""
        return 1.0 if self.lifted else 0.0


def _tcp_target(point: np.ndarray, normal: np.ndarray, gap: float, tcp_height: float) -> np.ndarray:
    return point + (gap - tcp_height) * normal


def plan_power_grasp(
    scene: Scene,
    arm: ArmModel,
    point: np.ndarray,
    normal: np.ndarray,
    rng: np.random.Generator,
    *,
    m: int = 8,
    gaps: Sequence[float] = GAPS,
    ik_options: IKOptions | None = None,
) -> tuple[PowerGraspPose | None, tuple[str, ...]]:
    """The reachable hand pose of highest manipulability for a candidate point, or None.

    point : (3,) float, m, world. normal : (3,) float, world, outward (any length > 0).
    For each of the m orientations (palm z = -normal), the smallest gap of ``gaps`` (m) at which
    the open ``ccyl`` hand does not overlap the object in ``scene``, then IK of ``arm`` for that
    TCP pose (``rng`` draws its restarts; ``ik_options`` None: the defaults). Returns the pose
    and one line per orientation saying what happened to it. Raises PlanningError for a bad
    point, normal, m or gaps.
    """
    p = np.asarray(point, dtype=float)
    if p.shape != (3,) or not np.all(np.isfinite(p)):
        raise PlanningError(f"plan_power_grasp point={point!r}; expected (3,) finite, m (world)")
    if not gaps or not all(np.isfinite(g) and g >= 0 for g in gaps):
        raise PlanningError(
            f"plan_power_grasp gaps={tuple(gaps)!r}; expected one or more distances >= 0 (m)"
        )
    rotations = orientations(normal, m)  # checks normal and m
    unit = -rotations[0][:, 2]
    tcp_height = float(getattr(scene.gripper, "tcp_height", arm.hand.tcp_height))
    best: PowerGraspPose | None = None
    notes: list[str] = []
    warm: np.ndarray | None = None
    for k, rot in enumerate(rotations):
        quat = matrix_to_quat(rot)
        clear = None
        for gap in gaps:
            target = _tcp_target(p, unit, float(gap), tcp_height)
            if open_gripper_collision(scene, target, quat, POWER_PRESHAPE) is None:
                clear = (float(gap), target)
                break
        if clear is None:
            notes.append(f"{k}: the open hand overlaps the object or the table at every gap")
            continue
        gap, target = clear
        pose = SE3(pos=tuple(target), quat=tuple(quat))
        result = solve_ik(arm, pose, rng, ik_options or IKOptions(), q_init=warm)
        if not result.success:
            notes.append(f"{k}: {result.reason}")
            continue
        warm = result.q
        value = manipulability(tcp_jacobian(arm, result.q))
        notes.append(f"{k}: reached at gap {gap * 100:.0f} cm, manipulability {value:.4f}")
        if best is None or value > best.manipulability:
            best = PowerGraspPose(p.copy(), unit.copy(), pose, gap, result.q.copy(), value, k)
    return best, tuple(notes)


def execute_grasp(
    scene: Scene, pose_world_tcp: SE3, n_region: int, preshape: str = POWER_PRESHAPE
) -> ExecutionResult:
    """Place the open hand at ``pose_world_tcp`` (m, world), close it, lift: the result.

    n_region : points of the region the grasp point came from (> 0), the measure's divisor.
    The closing is run once to read the joints (:func:`~grasplens.sim.trial.close_grasp`) and
    once more inside the whole trial (:func:`~grasplens.sim.trial.run_trial`, which resets the
    scene first), so the trial is bit for bit the simulator's. Raises PlanningError for
    n_region < 1.
    """
    if isinstance(n_region, bool) or not isinstance(n_region, int | np.integer) or n_region < 1:
        raise PlanningError(
            f"execute_grasp n_region={n_region!r}; expected the region's point count, an int >= 1"
        )
    pose_obj_tcp = scene.pose_world_obj.inverse() @ pose_world_tcp
    commanded = np.asarray(scene.gripper.closed_qpos(preshape), dtype=float)
    closed = close_grasp(scene, pose_obj_tcp, preshape)
    reached = np.full_like(commanded, np.nan)
    if closed is None:
        reached = scene.data.qpos[scene.joint_qpos].copy()
    trial = run_trial(scene, pose_obj_tcp, preshape)
    deviation = float(np.linalg.norm(commanded - reached))
    lifted = trial.outcome == "success"
    return ExecutionResult(
        outcome=trial.outcome,
        lifted=lifted,
        deviation=deviation,
        measure=deviation / int(n_region),
        n_region=int(n_region),
        joints_commanded=commanded,
        joints_reached=reached,
        reason=None if lifted else (trial.reason or trial.outcome),
        trial=trial,
    )

"""Inverse kinematics of the arm's TCP by damped least squares, and the best hand orientation.

:func:`solve_ik` moves the arm's seven joints until the TCP site's pose matches a target (position
and full orientation: the palm's z axis along the approach, the rotation about it), within the
joint limits and without the arm or the hand touching the table; :func:`best_configuration`
tries the m orientations of :func:`~grasplens.planning.kinematics.orientations` about a surface
normal and keeps the reachable one of highest manipulability (the seed's step 3). Not a motion
planner: only the final configuration is checked, not the path to it.

The step (Wampler / Nakamura's damped least squares) is dq = Jᵀ (J Jᵀ + λ² I)⁻¹ e with e the
6-vector of the position error (m) and the orientation error (the rotation vector of
R_target R_tcpᵀ, rad, world frame), plus a null-space term (I - Jᵀ (J Jᵀ + λ² I)⁻¹ J) that pulls
the joints towards the middle of their ranges; every step is capped to ``max_step`` rad and the
joints are clamped into their limits after it (a projected step). Each attempt starts from a seed:
the warm start if given, then Franka's ready pose, then configurations drawn uniformly within the
limits from the caller's ``numpy.random.Generator`` (the same generator state gives the same
answer).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import mujoco
import numpy as np

from grasplens.geometry.se3 import SE3, matrix_to_quat
from grasplens.planning.arm import PANDA_READY, ArmModel
from grasplens.planning.kinematics import (
    PlanningError,
    manipulability,
    orientations,
    set_configuration,
    table_contacts,
    tcp_jacobian,
)

__all__ = [
    "ArmConfiguration",
    "ConfigurationChoice",
    "IKOptions",
    "IKResult",
    "best_configuration",
    "solve_ik",
]


@dataclass(frozen=True)
class IKOptions:
    """Settings of :func:`solve_ik` (SI units).

    position_tolerance : m, orientation_tolerance : rad; an attempt converges below both.
    damping : λ (m or rad) of the damped least squares near the target; error_damping : c >= 0
    in the damping λ² + c |e|² (Sugihara's Levenberg-Marquardt damping: heavier far from the
    target, where the linear step overshoots). max_step : rad, the largest joint change of one
    iteration. null_gain : weight of the pull towards the middle of the joint ranges.
    max_iterations : per attempt. attempts : seeds tried at most (the warm start and the ready
    pose count). stall_iterations : an attempt whose error has not fallen by 1 % over this many
    iterations stops early (it is stuck at a limit or a local minimum).
    """

    position_tolerance: float = 1e-4
    orientation_tolerance: float = 1e-3
    damping: float = 0.01
    error_damping: float = 0.1
    max_step: float = 0.3
    null_gain: float = 0.05
    max_iterations: int = 200
    attempts: int = 16
    stall_iterations: int = 25

    def __post_init__(self) -> None:
        for name in (
            "position_tolerance",
            "orientation_tolerance",
            "damping",
            "max_step",
            "max_iterations",
            "attempts",
            "stall_iterations",
        ):
            value = getattr(self, name)
            if isinstance(value, bool) or not (np.isfinite(value) and value > 0):
                raise PlanningError(f"IKOptions {name}={value!r}; expected a positive number")
        for name in ("max_iterations", "attempts", "stall_iterations"):
            if not isinstance(getattr(self, name), int | np.integer):
                raise PlanningError(
                    f"IKOptions {name}={getattr(self, name)!r}; expected an integer"
                )
        for name in ("null_gain", "error_damping"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value >= 0):
                raise PlanningError(f"IKOptions {name}={value!r}; expected a number >= 0")


@dataclass(frozen=True, eq=False)
class IKResult:
    """What :func:`solve_ik` found.

    success : converged within the tolerances, inside the limits, touching nothing.
    q : (7,) float, rad: the solution, or the best configuration of the attempts when it failed
    (lowest error). position_error : m and orientation_error : rad of q. iterations : of the
    attempt that gave q; total_iterations : of every attempt. attempts : attempts made.
    reason : ``"reached"``, or why not (beyond reach, not converged, which geoms touch the table).
    contacts : the arm's and hand's geoms touching the table at q (empty unless that was the
    reason).
    """

    success: bool
    q: np.ndarray
    position_error: float
    orientation_error: float
    iterations: int
    total_iterations: int
    attempts: int
    reason: str
    contacts: tuple[str, ...] = ()

    @property
    def position_error_mm(self) -> float:
        return 1000.0 * self.position_error


def _rotation_error(rot_target: np.ndarray, rot: np.ndarray) -> np.ndarray:
    """(3,) rad, world frame: the rotation vector taking ``rot`` to ``rot_target``."""
    q_t, q_c = np.zeros(4), np.zeros(4)
    mujoco.mju_mat2Quat(q_t, rot_target.reshape(-1))
    mujoco.mju_mat2Quat(q_c, rot.reshape(-1))
    conj, err, vel = np.zeros(4), np.zeros(4), np.zeros(3)
    mujoco.mju_negQuat(conj, q_c)
    mujoco.mju_mulQuat(err, q_t, conj)
    mujoco.mju_quat2Vel(vel, err, 1.0)
    return vel


def _attempt(
    arm: ArmModel, seed: np.ndarray, pos: np.ndarray, rot: np.ndarray, options: IKOptions
) -> tuple[np.ndarray, float, float, int]:
    """One damped-least-squares run from ``seed``: (q, position error m, rotation error rad,
    iterations)."""
    d, site = arm.data, arm.tcp_site
    q = np.clip(seed, arm.q_min, arm.q_max)
    middle = (arm.q_min + arm.q_max) / 2
    span2 = (arm.q_max - arm.q_min) ** 2
    eye6, eye7 = np.eye(6), np.eye(7)
    lam2 = options.damping**2
    best, since = np.inf, 0
    e_pos = e_rot = np.inf
    for it in range(options.max_iterations + 1):
        set_configuration(arm, q)
        e = np.concatenate(
            [pos - d.site_xpos[site], _rotation_error(rot, d.site_xmat[site].reshape(3, 3))]
        )
        e_pos, e_rot = float(np.linalg.norm(e[:3])), float(np.linalg.norm(e[3:]))
        if (
            e_pos < options.position_tolerance and e_rot < options.orientation_tolerance
        ) or it == options.max_iterations:
            return q, e_pos, e_rot, it
        size = e_pos + e_rot
        if size < 0.99 * best:
            best, since = size, 0
        else:
            since += 1
            if since >= options.stall_iterations:
                return q, e_pos, e_rot, it
        jac = tcp_jacobian(arm)
        # Levenberg-Marquardt style damping (Sugihara 2011): heavy far from the target, where
        # the linearisation is poor, down to lam2 near it, where the step is nearly Gauss-Newton.
        damp = lam2 + options.error_damping * float(e @ e)
        inv = np.linalg.solve(jac @ jac.T + damp * eye6, np.hstack([e[:, None], jac]))
        dq = jac.T @ inv[:, 0]
        # Towards mid-range, scaled by each joint's range, in the task's (damped) null space.
        pull = options.null_gain * (middle - q) / span2
        dq += (eye7 - jac.T @ inv[:, 1:]) @ pull
        largest = np.max(np.abs(dq))
        if largest > options.max_step:
            dq *= options.max_step / largest
        q = np.clip(q + dq, arm.q_min, arm.q_max)
    raise AssertionError("unreachable: the loop returns at max_iterations")


def _check_q(arm: ArmModel, q: np.ndarray, label: str) -> np.ndarray:
    arr = np.asarray(q, dtype=float)
    if arr.shape != (7,) or not np.all(np.isfinite(arr)):
        raise PlanningError(f"{label}={q!r}; expected (7,) finite joint angles (rad)")
    return arr


def solve_ik(
    arm: ArmModel,
    pose_world_tcp: SE3,
    rng: np.random.Generator,
    options: IKOptions = IKOptions(),
    q_init: np.ndarray | None = None,
) -> IKResult:
    """Joint angles putting the TCP site at ``pose_world_tcp`` (position m and orientation, world).

    rng : draws the random seeds (after ``q_init`` (7,) rad, if given, and the ready pose).
    A target farther from the shoulder than the arm's reach is reported unreachable at once
    (0 iterations). A converged configuration whose arm touches the table is rejected and the
    next seed tried; if every converged one touched it, the result says so and lists the geoms.
    One whose hand touches it ends the search at once: the hand's pose is the target's, whatever
    the arm does (the fingers at the open preshape of ``arm.preshape``). Never raises for an
    unreachable or colliding target: ``success`` is False and ``reason`` says why.
    Raises PlanningError for a q_init that is not (7,) finite.
    """
    pos = np.asarray(pose_world_tcp.pos, dtype=float)
    rot = pose_world_tcp.rotation
    seeds: list[np.ndarray] = []
    if q_init is not None:
        seeds.append(_check_q(arm, q_init, "solve_ik q_init"))
    seeds.append(PANDA_READY)
    distance = float(np.linalg.norm(pos - arm.shoulder_world))
    if distance > arm.reach:
        return IKResult(
            success=False,
            q=np.clip(seeds[0], arm.q_min, arm.q_max),  # a q_init may lie outside the limits
            position_error=float("nan"),
            orientation_error=float("nan"),
            iterations=0,
            total_iterations=0,
            attempts=0,
            reason=(
                f"unreachable: target {distance:.3f} m from the shoulder, beyond the arm's "
                f"reach of {arm.reach:.3f} m"
            ),
        )
    total = 0
    best: tuple[float, np.ndarray, float, float, int] | None = None
    colliding: tuple[np.ndarray, float, float, int, tuple[str, ...]] | None = None
    for k in range(options.attempts):
        seed = seeds[k] if k < len(seeds) else rng.uniform(arm.q_min, arm.q_max)
        q, e_pos, e_rot, its = _attempt(arm, seed, pos, rot, options)
        total += its
        if e_pos < options.position_tolerance and e_rot < options.orientation_tolerance:
            contacts = table_contacts(arm, q)
            if not contacts:
                return IKResult(True, q, e_pos, e_rot, its, total, k + 1, "reached")
            if colliding is None:
                colliding = (q, e_pos, e_rot, its, contacts)
            if arm.hand_geoms.intersection(contacts):
                # The hand's pose is the target's whatever the arm does: no seed can help.
                reason = (
                    f"collision: the hand touches the table at this pose ({', '.join(contacts)})"
                )
                return IKResult(False, q, e_pos, e_rot, its, total, k + 1, reason, contacts)
            continue
        score = e_pos + e_rot
        if best is None or score < best[0]:
            best = (score, q, e_pos, e_rot, its)
    if colliding is not None:
        q, e_pos, e_rot, its, contacts = colliding
        reason = f"collision: reached, but {', '.join(contacts)} touch the table"
        return IKResult(False, q, e_pos, e_rot, its, total, options.attempts, reason, contacts)
    assert best is not None
    _, q, e_pos, e_rot, its = best
    reason = (
        f"not converged in {options.attempts} attempts: best residual "
        f"{1000 * e_pos:.2f} mm, {np.rad2deg(e_rot):.2f} deg"
    )
    return IKResult(False, q, e_pos, e_rot, its, total, options.attempts, reason)


@dataclass(frozen=True)
class ArmConfiguration:
    """A reachable, collision-free hand pose and the arm configuration that reaches it.

    pose_world_tcp : the TCP pose (m, world). joints : (7,) float, rad. manipulability :
    translational Yoshikawa measure at ``joints`` (m³, :func:`manipulability`'s default).
    orientation : index k of the rotation 2 pi k / m about the normal.
    """

    pose_world_tcp: SE3
    joints: np.ndarray = field(compare=False)
    manipulability: float
    orientation: int


@dataclass(frozen=True, eq=False)
class ConfigurationChoice:
    """The outcome of :func:`best_configuration`: ``chosen`` (None when no orientation is
    reachable without collision) and one :class:`IKResult` per orientation, in order."""

    chosen: ArmConfiguration | None
    results: tuple[IKResult, ...]

    @property
    def reasons(self) -> tuple[str, ...]:
        """One line per orientation: ``"k: reached"`` or why it was not."""
        return tuple(f"{k}: {r.reason}" for k, r in enumerate(self.results))

    @property
    def reachable(self) -> int:
        return sum(r.success for r in self.results)


def best_configuration(
    arm: ArmModel,
    point: np.ndarray,
    normal: np.ndarray,
    m: int,
    rng: np.random.Generator,
    options: IKOptions = IKOptions(),
    standoff: float = 0.0,
) -> ConfigurationChoice:
    """The reachable hand orientation about ``normal`` with the highest manipulability.

    point : (3,) float, m, world: the candidate grasp point on the surface. normal : (3,) float,
    world, its outward normal. The TCP target is point + standoff * unit normal (m; 0 puts the
    TCP, where the closed fingers meet, on the surface) with the m orientations of
    :func:`orientations` (palm z = -normal). Each is solved by :func:`solve_ik` (the previous
    orientation's solution, when there is one, as its first seed); among the successes the one
    with the largest translational manipulability is chosen (ties: the lowest k).
    Raises PlanningError for a point that is not (3,) finite or a negative or non-finite standoff.
    """
    p = np.asarray(point, dtype=float)
    if p.shape != (3,) or not np.all(np.isfinite(p)):
        raise PlanningError(f"best_configuration point={point!r}; expected (3,) finite, m")
    if not (np.isfinite(standoff) and standoff >= 0):
        raise PlanningError(f"best_configuration standoff={standoff!r}; expected metres >= 0")
    rotations = orientations(normal, m)
    unit = rotations[0][:, 2]  # = -normal / |normal|
    target = p - standoff * unit
    results: list[IKResult] = []
    chosen: ArmConfiguration | None = None
    warm: np.ndarray | None = None
    for k, rot in enumerate(rotations):
        pose = SE3(pos=tuple(target), quat=tuple(matrix_to_quat(rot)))
        result = solve_ik(arm, pose, rng, options, q_init=warm)
        results.append(result)
        if not result.success:
            continue
        warm = result.q
        value = manipulability(tcp_jacobian(arm, result.q))
        if chosen is None or value > chosen.manipulability:
            chosen = ArmConfiguration(pose, result.q.copy(), value, k)
    return ConfigurationChoice(chosen=chosen, results=tuple(results))

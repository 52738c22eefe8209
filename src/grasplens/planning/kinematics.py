"""Forward kinematics, Jacobians, Yoshikawa manipulability, table contacts and hand orientations.

Plain functions on an :class:`~grasplens.planning.arm.ArmModel` and on arrays: the TCP pose and
its Jacobian at a joint configuration (from MuJoCo: ``mj_kinematics``, ``mj_jacSite``), the
manipulability measure of a Jacobian, which arm or hand geoms touch the table, and the m hand
orientations about a surface normal. The IK that uses them is :mod:`grasplens.planning.ik`.

Jacobians here are (6, 7): rows 0-2 the TCP's linear velocity (m/s per rad/s), rows 3-5 its
angular velocity (rad/s per rad/s), both in the world frame, columns the arm's joints 1..7.
"""

from __future__ import annotations

from typing import Literal

import mujoco
import numpy as np

from grasplens.errors import PlanningError
from grasplens.geometry.se3 import SE3, matrix_to_quat
from grasplens.planning.arm import ArmModel

__all__ = [
    "PlanningError",
    "manipulability",
    "orientations",
    "set_configuration",
    "table_contacts",
    "tcp_jacobian",
    "tcp_pose",
]


#: Which rows of a (6, n) Jacobian each ``part`` of :func:`manipulability` uses.
_PARTS: dict[str, slice] = {"translation": slice(0, 3), "full": slice(0, 6)}


def manipulability(
    jacobian: np.ndarray, part: Literal["translation", "full"] = "translation"
) -> float:
    """Yoshikawa's manipulability sqrt(det(J Jᵀ)) (Yoshikawa 1985).

    jacobian : (3, n) or (6, n) float. A (6, n) Jacobian has the linear rows first (m/rad) and
    the angular rows after (rad/rad), as :func:`tcp_jacobian` returns. part : ``"translation"``
    (the default) uses rows 0-2 only, the translational manipulability in m³ per rad³ for a 7-joint
    arm's 3 x 7 block; ``"full"`` uses all six rows. The default is the translational part because
    the full measure multiplies metres with radians, so its value and the ranking it gives change
    with the length unit; a (3, n) Jacobian is taken as translational rows (``part="full"`` then
    is an error). Returns a float >= 0 (0 at a singularity, and whenever n < rows).
    Raises PlanningError for another shape, a non-finite entry or an unknown part.
    """
    jac = np.asarray(jacobian, dtype=float)
    if part not in _PARTS:
        raise PlanningError(
            f"manipulability part={part!r}; expected one of {', '.join(map(repr, _PARTS))}"
        )
    if jac.ndim != 2 or jac.shape[0] not in (3, 6):
        raise PlanningError(
            f"manipulability needs a (3, n) or (6, n) Jacobian, got shape {jac.shape}; pass "
            "the stacked linear and angular rows of mj_jacSite (tcp_jacobian)"
        )
    if jac.shape[0] == 3 and part == "full":
        raise PlanningError(
            "manipulability part='full' needs a (6, n) Jacobian, got (3, n) translational rows; "
            "pass the whole Jacobian or part='translation'"
        )
    if not np.all(np.isfinite(jac)):
        raise PlanningError(f"manipulability: the Jacobian has non-finite entries: {jac!r}")
    rows = jac[_PARTS[part]]
    return float(np.sqrt(max(np.linalg.det(rows @ rows.T), 0.0)))


def set_configuration(arm: ArmModel, q: np.ndarray) -> None:
    """Write the arm's joints (7,) rad and the hand's open preshape into ``arm.data``; run the
    forward kinematics (positions, and the motion axes ``mj_jacSite`` reads)."""
    d = arm.data
    d.qpos[arm.qpos_adr] = q
    d.qpos[arm.hand_qpos_adr] = arm.hand_qpos
    mujoco.mj_kinematics(arm.model, d)
    mujoco.mj_comPos(arm.model, d)  # cdof: mj_jacSite is all zeros without it


def tcp_pose(arm: ArmModel, q: np.ndarray) -> SE3:
    """T_world_tcp at joint angles q : (7,) float, rad (forward kinematics)."""
    set_configuration(arm, np.asarray(q, dtype=float))
    rot = arm.data.site_xmat[arm.tcp_site].reshape(3, 3)
    return SE3(pos=tuple(arm.data.site_xpos[arm.tcp_site]), quat=tuple(matrix_to_quat(rot)))


def tcp_jacobian(arm: ArmModel, q: np.ndarray | None = None) -> np.ndarray:
    """(6, 7) float: the TCP site's Jacobian (linear rows, then angular; world frame) over the
    arm's joints, from ``mj_jacSite``. q : (7,) rad, or None to use the kinematics already in
    ``arm.data`` (after :func:`set_configuration`)."""
    if q is not None:
        set_configuration(arm, np.asarray(q, dtype=float))
    nv = arm.model.nv
    jacp, jacr = np.zeros((3, nv)), np.zeros((3, nv))
    mujoco.mj_jacSite(arm.model, arm.data, jacp, jacr, arm.tcp_site)
    return np.vstack([jacp[:, arm.dof_adr], jacr[:, arm.dof_adr]])


def table_contacts(arm: ArmModel, q: np.ndarray | None = None) -> tuple[str, ...]:
    """Names of the arm's and the hand's geoms that touch or penetrate the table at q (7,) rad
    (``mj_collision``; the hand at its open preshape). Empty when the configuration is free.
    q None uses the kinematics already in ``arm.data``."""
    if q is not None:
        set_configuration(arm, np.asarray(q, dtype=float))
    m, d = arm.model, arm.data
    mujoco.mj_collision(m, d)
    mine = set(arm.collision_geoms.tolist())
    hits: list[str] = []
    for contact in d.contact[: d.ncon]:
        pair = {int(contact.geom1), int(contact.geom2)}
        if arm.table_geom in pair:
            for geom in sorted(pair & mine):
                name = arm.geom_name(geom)
                if name not in hits:
                    hits.append(name)
    return tuple(hits)


def orientations(normal: np.ndarray, m: int) -> np.ndarray:
    """The m hand orientations for a surface normal: (m, 3, 3) rotation matrices R_world_tcp.

    normal : (3,) float, world frame, the surface's outward normal (any length > 0). Each R has
    its z column (the palm's normal, the approach direction of the TCP frame) = -normal, so the
    palm faces the surface and the hand moves along -normal into it; the x columns (the axis the
    fingers close along) are the reference x turned by 2 pi k / m, k = 0..m-1, about that z
    (right-handed). The reference x is the world x axis projected onto the tangent plane (the
    world y axis when the normal is within 1e-6 of parallel to x), so the set is deterministic.
    Raises PlanningError for a normal that is not a finite non-zero 3-vector or m not an int >= 1.
    """
    n = np.asarray(normal, dtype=float)
    if n.shape != (3,) or not np.all(np.isfinite(n)) or np.linalg.norm(n) < 1e-12:
        raise PlanningError(
            f"orientations: normal={normal!r}; expected a finite non-zero (3,) vector (world)"
        )
    if isinstance(m, bool) or not isinstance(m, int | np.integer) or m < 1:
        raise PlanningError(f"orientations: m={m!r}; expected an integer >= 1 (rotations)")
    z = -n / np.linalg.norm(n)
    ref = np.array([1.0, 0.0, 0.0])
    if abs(z @ ref) > 1 - 1e-6:
        ref = np.array([0.0, 1.0, 0.0])
    x0 = ref - (ref @ z) * z
    x0 /= np.linalg.norm(x0)
    y0 = np.cross(z, x0)
    angles = 2 * np.pi * np.arange(int(m)) / int(m)
    c, s = np.cos(angles)[:, None], np.sin(angles)[:, None]
    x = c * x0 + s * y0
    y = np.cross(z, x)
    return np.stack([x, y, np.broadcast_to(z, x.shape)], axis=-1)

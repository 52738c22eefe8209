"""A Franka Emika Panda built in code from its DH parameters, the three-finger hand on its flange.

For planning only: the compiled model answers kinematic questions (where is the TCP, its
Jacobian, does the arm or the hand touch the table) for :mod:`grasplens.planning.kinematics`.
It is not a dynamics model of the Panda (the capsules' masses are MuJoCo's default density, not
Franka's inertias) and not the scene of a grasp trial (:mod:`grasplens.sim.scene` simulates the
hand alone).

Numbers: the modified (Craig) DH parameters, the flange offset and the joint limits are those of
Franka's documentation, "Robot and interface specifications" (frankaemika.github.io/docs/
control_parameters.html: "Denavit-Hartenberg parameters" and "Limits for Panda"). Each row i
gives (a_{i-1}, d_i, alpha_{i-1}); frame i is frame i-1 moved by Rot_x(alpha) Trans_x(a)
Rot_z(theta_i) Trans_z(d). In MuJoCo, body i sits at pos (a, -d sin alpha, d cos alpha), quat
Rot_x(alpha) in body i-1, with its hinge about its own z through its origin (a rotation about z
commutes with the translation along z, so the DH chain and the body tree are the same).

Collision: one capsule per link, from its frame's origin to the next one's (a sphere where the
two coincide), radii roughly the Panda's link radii. The arm's geoms and the hand's collide with
the table and with nothing else (the gripper's bitmasks of :mod:`grasplens.grippers.base`), so
``mj_collision`` lists exactly the arm/hand-table contacts; self-collision is not modelled.

Frames (world = the table's frame, as in the simulator's ``table`` context): the table top is the
plane z = 0 over ``TABLE_HALF_EXTENTS`` around the origin, and the arm's base frame (Franka's
frame 0) is at ``DEFAULT_BASE_POSE``: 0.55 m along -x from the table's centre, 0.15 m beyond the
table's edge at x = -0.4, at the height of the table top, its x axis towards the table (a
pedestal that is not modelled). The hand is mounted on the flange with its palm's back face on
the flange, no rotation about the flange's z (Franka's own hand turns -45 degrees; the SDH-2's
adapter does not): the TCP frame (site ``tcp``) is the hand's TCP frame of
:mod:`grasplens.grippers.three_finger`, +z the approach direction, ``tcp_height`` + the palm's
thickness in front of the flange along its z.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from grasplens.geometry.se3 import SE3
from grasplens.grippers.base import (
    ENV_CONAFFINITY,
    ENV_CONTYPE,
    ENV_GROUP,
    GRIPPER_CONAFFINITY,
    GRIPPER_CONTYPE,
)
from grasplens.grippers.three_finger import SDH2, ThreeFinger

__all__ = [
    "ARM_GROUP",
    "DEFAULT_BASE_POSE",
    "FLANGE_OFFSET",
    "PANDA_DH",
    "PANDA_LINK_RADII",
    "PANDA_Q_MAX",
    "PANDA_Q_MIN",
    "PANDA_READY",
    "TABLE_HALF_EXTENTS",
    "ArmModel",
    "build_arm",
]

#: Panda modified DH parameters (a_{i-1} m, d_i m, alpha_{i-1} rad) of joints 1..7 (Franka docs).
PANDA_DH: tuple[tuple[float, float, float], ...] = (
    (0.0, 0.333, 0.0),
    (0.0, 0.0, -np.pi / 2),
    (0.0, 0.316, np.pi / 2),
    (0.0825, 0.0, np.pi / 2),
    (-0.0825, 0.384, -np.pi / 2),
    (0.0, 0.0, np.pi / 2),
    (0.088, 0.0, np.pi / 2),
)
#: Flange frame in frame 7: d = 0.107 m along z (Franka docs, "Flange" row).
FLANGE_OFFSET = 0.107
#: Joint limits (rad), Franka docs "Limits for Panda".
PANDA_Q_MIN = np.array([-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973])
PANDA_Q_MAX = np.array([2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973])
#: Franka's "ready" pose (rad): the first IK seed, well inside every limit.
PANDA_READY = np.array([0.0, -np.pi / 4, 0.0, -3 * np.pi / 4, 0.0, np.pi / 2, np.pi / 4])
#: Capsule radius (m) of the base and of links 1..7.
PANDA_LINK_RADII = (0.07, 0.07, 0.065, 0.06, 0.055, 0.055, 0.05, 0.045)

#: Half extents (m) of the table box; its top face is z = 0, centred on the world origin.
TABLE_HALF_EXTENTS = (0.4, 0.6, 0.375)
#: T_world_base: the Panda's base frame beside the table (see the module docstring).
DEFAULT_BASE_POSE = SE3(pos=(-0.55, 0.0, 0.0))

ARM_GROUP = 3  # geom group of the arm's capsules (the hand's are GRIPPER_GROUP, the table ENV)


@dataclass(eq=False)
class ArmModel:
    """A compiled arm + hand + table model and the indices IK needs.

    ``data`` is a scratch ``MjData`` the kinematics functions overwrite: one ``ArmModel`` per
    thread. joint_ids, qpos_adr, dof_adr : (7,) int, the arm's joints 1..7. q_min, q_max : (7,)
    float, rad. hand_qpos_adr : (j,) int and hand_qpos : (j,) float, rad, the hand's joints held
    at the open preshape. collision_geoms : (g,) int, the arm's and the hand's geoms that collide;
    hand_geoms : the names of the hand's (their pose depends on the TCP pose only).
    """

    model: mujoco.MjModel
    data: mujoco.MjData
    joint_ids: np.ndarray
    qpos_adr: np.ndarray
    dof_adr: np.ndarray
    q_min: np.ndarray
    q_max: np.ndarray
    tcp_site: int
    table_geom: int
    collision_geoms: np.ndarray
    hand_geoms: frozenset[str]
    hand_qpos_adr: np.ndarray
    hand_qpos: np.ndarray
    pose_world_base: SE3
    hand: ThreeFinger
    preshape: str
    reach: float  # m: an upper bound on |TCP - shoulder| (sum of the segment lengths)
    shoulder_world: np.ndarray  # (3,) m, world: joint 2's origin, fixed for every q

    def geom_name(self, geom: int) -> str:
        return mujoco.mj_id2name(self.model, mujoco.mjtObj.mjOBJ_GEOM, geom) or f"geom{geom}"


def _dh_body_frame(a: float, d: float, alpha: float) -> tuple[list[float], list[float]]:
    """(pos, quat wxyz) of frame i in frame i-1 at theta_i = 0 (modified DH)."""
    pos = [a, -d * np.sin(alpha), d * np.cos(alpha)]
    quat = [np.cos(alpha / 2), np.sin(alpha / 2), 0.0, 0.0]
    return pos, quat


def _link_capsule(body: mujoco.MjsBody, name: str, end: np.ndarray, radius: float) -> None:
    """A capsule from the body's origin to ``end`` (body frame, m); a sphere if they coincide."""
    common = dict(
        name=name,
        contype=GRIPPER_CONTYPE,
        conaffinity=GRIPPER_CONAFFINITY,
        group=ARM_GROUP,
        rgba=[0.9, 0.9, 0.92, 1],
    )
    if np.linalg.norm(end) < 1e-9:
        body.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[radius, 0, 0], **common)
    else:
        body.add_geom(
            type=mujoco.mjtGeom.mjGEOM_CAPSULE,
            fromto=[0.0, 0.0, 0.0, *end],
            size=[radius, 0, 0],
            **common,
        )


def _add_panda(spec: mujoco.MjSpec, pose_world_base: SE3) -> tuple[mujoco.MjsBody, list[str]]:
    """The seven links of the Panda under the world body; (the flange body, the joint names)."""
    base = spec.worldbody.add_body(
        name="panda_link0", pos=list(pose_world_base.pos), quat=list(pose_world_base.quat)
    )
    frames = [_dh_body_frame(*row) for row in PANDA_DH] + [
        ([0.0, 0.0, FLANGE_OFFSET], [1, 0, 0, 0])
    ]
    _link_capsule(base, "panda_link0", np.array(frames[0][0]), PANDA_LINK_RADII[0])
    parent, names = base, []
    unit = 1.0 if spec.compiler.degree else np.pi / 180  # ranges below are given in degrees
    for i in range(7):
        pos, quat = frames[i]
        body = parent.add_body(name=f"panda_link{i + 1}", pos=pos, quat=quat)
        name = f"panda_joint{i + 1}"
        body.add_joint(
            name=name,
            type=mujoco.mjtJoint.mjJNT_HINGE,
            axis=[0, 0, 1],
            range=[np.rad2deg(PANDA_Q_MIN[i]) * unit, np.rad2deg(PANDA_Q_MAX[i]) * unit],
            limited=mujoco.mjtLimited.mjLIMITED_TRUE,
            damping=1.0,
        )
        _link_capsule(
            body, f"panda_link{i + 1}", np.array(frames[i + 1][0]), PANDA_LINK_RADII[i + 1]
        )
        names.append(name)
        parent = body
    flange = parent.add_body(name="panda_flange", pos=frames[7][0])
    return flange, names


def build_arm(
    hand: ThreeFinger = SDH2,
    pose_world_base: SE3 = DEFAULT_BASE_POSE,
    preshape: str = "ccyl",
) -> ArmModel:
    """Compile the Panda, the three-finger hand on its flange and the table.

    hand : the hand's parameters (its ``build`` adds its bodies under the TCP body, which is fixed
    to the flange). pose_world_base : T_world_base of the arm's base frame (m). preshape : the
    hand's preshape whose open joint angles the collision checks use (``ccyl``, the power grasp).
    Returns the model with the arm's joint ids, qpos/dof addresses, limits and the TCP site id.
    Raises GripperError for a preshape the hand does not have.
    """
    hand.check_preshape(preshape)
    spec = mujoco.MjSpec()
    spec.modelname = "panda_three_finger"
    spec.worldbody.add_geom(
        name="table",
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=list(TABLE_HALF_EXTENTS),
        pos=[0.0, 0.0, -TABLE_HALF_EXTENTS[2]],
        contype=ENV_CONTYPE,
        conaffinity=ENV_CONAFFINITY,
        group=ENV_GROUP,
        rgba=[0.7, 0.7, 0.7, 1],
    )
    flange, joint_names = _add_panda(spec, pose_world_base)
    # The palm's back face is tcp_height + its thickness behind the TCP (ThreeFinger.build).
    mount = hand.tcp_height + hand.palm_size[2]
    tcp = flange.add_body(name="tcp", pos=[0.0, 0.0, mount])
    tcp.add_site(name="tcp", size=[0.01, 0, 0])
    build = hand.build(spec, tcp)
    model = spec.compile()
    data = mujoco.MjData(model)

    def ids(kind: mujoco.mjtObj, names: list[str] | tuple[str, ...]) -> np.ndarray:
        return np.array([mujoco.mj_name2id(model, kind, n) for n in names], dtype=int)

    joint_ids = ids(mujoco.mjtObj.mjOBJ_JOINT, joint_names)
    hand_joints = ids(mujoco.mjtObj.mjOBJ_JOINT, build.joints)
    hand_geoms = [g for finger in build.finger_geoms for g in finger] + ["palm"]
    arm_geoms = ["panda_link0"] + [f"panda_link{i + 1}" for i in range(7)]
    collision_geoms = ids(mujoco.mjtObj.mjOBJ_GEOM, arm_geoms + hand_geoms)
    frames = [np.array(_dh_body_frame(*row)[0]) for row in PANDA_DH[2:]]
    reach = float(sum(np.linalg.norm(p) for p in frames) + FLANGE_OFFSET + mount)
    shoulder = pose_world_base.apply(np.array([0.0, 0.0, PANDA_DH[0][1]]))
    return ArmModel(
        model=model,
        data=data,
        joint_ids=joint_ids,
        qpos_adr=model.jnt_qposadr[joint_ids].astype(int),
        dof_adr=model.jnt_dofadr[joint_ids].astype(int),
        q_min=PANDA_Q_MIN.copy(),
        q_max=PANDA_Q_MAX.copy(),
        tcp_site=mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, "tcp"),
        table_geom=mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "table"),
        collision_geoms=collision_geoms,
        hand_geoms=frozenset(hand_geoms),
        hand_qpos_adr=model.jnt_qposadr[hand_joints].astype(int),
        hand_qpos=hand.open_qpos(preshape),
        pose_world_base=pose_world_base,
        hand=hand,
        preshape=preshape,
        reach=reach,
        shoulder_world=shoulder,
    )

"""A parallel-jaw gripper like the Schunk PG 70: two fingers coupled to one DOF, rubber pads.

The fingers slide along ±x of the TCP frame; their coupling is an equality constraint, so one
force-limited position actuator drives both. The TCP is the centre between the pads.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from grasplens.grippers.base import (
    GRIPPER_CONAFFINITY,
    GRIPPER_CONTYPE,
    GRIPPER_GROUP,
    Gripper,
    GripperBuild,
    check_positive,
    hard_limits,
)

__all__ = ["ParallelJaw", "PG70"]


#: Upper bounds of the jaw's parameters (value, unit): the PG 70 grips with up to 200 N per
#: finger and the strongest industrial parallel grippers with a few kN; 10 kN, 1 m of stroke or
#: 10 m/s are slips of digits or units, not hands.
_HIGHS: dict[str, tuple[float, str]] = {
    "max_opening": (1.0, "m"),
    "grip_force": (10_000.0, "N"),
    "pad_thickness": (0.1, "m"),
    "finger_mass": (100.0, "kg"),
    "close_speed": (10.0, "m/s"),
}


@dataclass(frozen=True)
class ParallelJaw(Gripper):
    """Parameters of a two-finger parallel gripper (SI units).

    max_opening : distance between the pad faces when open (m).
    grip_force : normal force each pad applies once it presses on the object (N).
    pad_size : (width along y, height along z) of each pad's contact face (m).
    pad_friction : sliding friction of the pads. Contacts with an object use the object's
        friction (see ``grasplens.sim.scene``); this applies to pad-table contacts.
    close_speed : speed at which each finger closes before contact (m/s).
    finger_armature : reflected inertia of the drive on each finger joint (kg). MuJoCo's soft
        contacts sink in proportion to force / effective mass, so a geared drive's inertia
        matters for how deep an 80 N squeeze presses the pads into the object.
    """

    name: str = "parallel_jaw"
    max_opening: float = 0.068
    grip_force: float = 80.0
    pad_size: tuple[float, float] = (0.02, 0.03)
    pad_thickness: float = 0.008
    pad_friction: float = 1.0
    finger_mass: float = 0.1
    close_speed: float = 0.3
    finger_armature: float = 1.0
    palm_size: tuple[float, float, float] = (0.09, 0.06, 0.04)

    def __post_init__(self) -> None:
        check_positive(
            self,
            "parallel jaw",
            ("max_opening", "grip_force", "pad_thickness", "finger_mass", "close_speed"),
            _HIGHS,
        )

    @property
    def preshapes(self) -> tuple[str, ...]:
        return ("c0",)

    @property
    def stroke(self) -> float:
        """Travel of each finger from open to touching the other (m)."""
        return self.max_opening / 2

    def build(self, spec: mujoco.MjSpec, base: mujoco.MjsBody) -> GripperBuild:
        half_w, half_h = self.pad_size[0] / 2, self.pad_size[1] / 2
        half_t = self.pad_thickness / 2
        px, py, pz = (s / 2 for s in self.palm_size)
        # Palm sits behind the fingers: its front face is 1 cm behind the pads' back edge.
        palm_front = -half_h - 0.01 - 0.02
        base.add_geom(
            name="palm",
            type=mujoco.mjtGeom.mjGEOM_BOX,
            size=[px, py, pz],
            pos=[0, 0, palm_front - pz],
            contype=GRIPPER_CONTYPE,
            conaffinity=GRIPPER_CONAFFINITY,
            group=GRIPPER_GROUP,
            rgba=[0.3, 0.3, 0.35, 1],
        )
        joints, finger_geoms = [], []
        for i, side in enumerate((1.0, -1.0)):
            finger = base.add_body(name=f"finger{i}", pos=[0, 0, 0], gravcomp=1.0)
            joint = finger.add_joint(
                name=f"finger{i}_slide",
                type=mujoco.mjtJoint.mjJNT_SLIDE,
                axis=[-side, 0, 0],
                range=[0, self.stroke],
                limited=mujoco.mjtLimited.mjLIMITED_TRUE,
                damping=self.grip_force / self.close_speed,
                armature=self.finger_armature,
            )
            # Closed, the actuator keeps pushing (its target lies past closure so that the
            # force limit sets the squeeze): only a hard limit stops the pads at opening 0.
            hard_limits(joint)
            joints.append(joint.name)
            x_pad = side * (self.max_opening / 2 + half_t)
            finger.add_geom(
                name=f"finger{i}_pad",
                type=mujoco.mjtGeom.mjGEOM_BOX,
                size=[half_t, half_w, half_h],
                pos=[x_pad, 0, 0],
                friction=[self.pad_friction, 0.005, 0.0001],
                condim=4,
                contype=GRIPPER_CONTYPE,
                conaffinity=GRIPPER_CONAFFINITY,
                group=GRIPPER_GROUP,
                mass=self.finger_mass * 0.3,
                rgba=[0.1, 0.1, 0.1, 1],
            )
            link_len = palm_front - (-half_h)
            finger.add_geom(
                name=f"finger{i}_link",
                type=mujoco.mjtGeom.mjGEOM_BOX,
                size=[half_t * 1.5, half_w, -link_len / 2],
                pos=[x_pad + side * half_t * 2.5, 0, -half_h + link_len / 2],
                contype=GRIPPER_CONTYPE,
                conaffinity=GRIPPER_CONAFFINITY,
                group=GRIPPER_GROUP,
                mass=self.finger_mass * 0.7,
                rgba=[0.6, 0.6, 0.65, 1],
            )
            finger_geoms.append((f"finger{i}_pad", f"finger{i}_link"))
        eq = spec.add_equality(
            name="finger_coupling",
            type=mujoco.mjtEq.mjEQ_JOINT,
            objtype=mujoco.mjtObj.mjOBJ_JOINT,
            name1=joints[1],
            name2=joints[0],
            solref=[0.005, 1.0],
        )
        eq.data = [0, 1, 0, 0, 0] + [0] * 6 + [1]  # q1 = q0
        # The coupling carries half of the actuator force to the other finger, so the actuator's
        # limit is twice the per-pad force. The target lies past full closure so that the force
        # limit, not the position error, sets the squeeze.
        kp = 4.0 * self.grip_force / self.stroke
        spec.add_actuator(
            name="close",
            target=joints[0],
            trntype=mujoco.mjtTrn.mjTRN_JOINT,
            gaintype=mujoco.mjtGain.mjGAIN_FIXED,
            biastype=mujoco.mjtBias.mjBIAS_AFFINE,
            gainprm=[kp] + [0] * 9,
            biasprm=[0, -kp, 0] + [0] * 7,
            ctrlrange=[0, 2 * self.stroke],
            ctrllimited=True,
            forcerange=[-2 * self.grip_force, 2 * self.grip_force],
            forcelimited=True,
        )
        return GripperBuild(
            actuators=("close",), joints=tuple(joints), finger_geoms=tuple(finger_geoms)
        )

    def open_qpos(self, preshape: str) -> np.ndarray:
        self.check_preshape(preshape)
        return np.zeros(2)

    def close_ctrl(self, preshape: str) -> np.ndarray:
        self.check_preshape(preshape)
        return np.array([2 * self.stroke])

    def closed_qpos(self, preshape: str) -> np.ndarray:
        self.check_preshape(preshape)
        return np.full(2, self.stroke)

    def opening(self, qpos: np.ndarray) -> float:
        """Distance between the pad faces (m)."""
        return float(self.max_opening - qpos[0] - qpos[1])


PG70 = ParallelJaw()

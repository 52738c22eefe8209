"""A soft three-finger hand: compliant pneumatic-like fingers on a hard palm (seed 000, II.A).

Three fingers stand on a hard disc palm at 120° about its centre line; each finger is a chain
of ``n_links`` short links on hinges with joint stiffness and damping, so it bends smoothly and
gives where it meets the object, like a cast silicone finger. One pressure-like actuator drives
the whole hand: a force actuator on a fixed tendon that couples every finger joint with
coefficient 1, so ``ctrl`` = pressure in [0, 1] puts the same torque ``pressure x
joint_torque`` on every joint, and stiffness turns that torque into a progressive, roughly
constant-curvature curl. Fingers blocked by the object stop there while their free links keep
curling: the joint angles then differ from the free curl. This module builds the hand; how a
trial drives it lives in ``grasplens.sim``.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from grasplens.errors import GripperError
from grasplens.grippers.base import (
    GRIPPER_CONAFFINITY,
    GRIPPER_CONTYPE,
    GRIPPER_GROUP,
    Gripper,
    GripperBuild,
    check_positive,
    hard_limits,
)

__all__ = ["BLOCKING_FORCE", "BLOCKING_FORCE_RANGE", "SOFT_HAND", "SoftHand", "fingertip_positions"]

#: Blocking force of one finger of ``SOFT_HAND`` at full pressure, N: its tip pressed against a
#: fixed wall at the rest pose (measured in MuJoCo, tests/grippers/test_soft_hand.py). The static
#: estimate joint_torque / finger length = 0.21 / 0.12 = 1.75 N is lower because the blocked
#: finger buckles: its root flares out and its tip links press sideways as well.
BLOCKING_FORCE = 2.7
#: What cast pneumatic bending fingers of this size (the Soft Robotics Toolkit designs seed 000
#: used, II.A) push at their tip when blocked, N. The paper gives no force. The toolkit's
#: fiber-reinforced actuator's blocked tip force is modelled and measured by Polygerinos et al.,
#: "Modeling of Soft Fiber-Reinforced Bending Actuators", IEEE T-RO 31(3):778-789, 2015; this
#: range is the commonly quoted order of magnitude, not a value read from that paper's figures.
BLOCKING_FORCE_RANGE = (1.0, 5.0)

_FINGERS = 3
_PRESHAPES = ("open",)


@dataclass(frozen=True)
class SoftHand(Gripper):
    """Parameters of the soft three-finger hand (SI units).

    palm_radius, palm_thickness : the hard disc palm (m); its +z face carries the fingers.
    base_radius : distance of each finger's root from the palm's centre line (m).
    n_links : links per finger; link_length (m) each, so a finger is n_links x link_length long.
    link_width, link_thickness : cross-section across and along the bending direction (m),
        about that of a Soft Robotics Toolkit finger.
    rest_angle : angle of every joint at zero pressure (rad, springref); negative flares the
        unpressurised finger outwards, so the open hand is wider than its palm.
    joint_stiffness : N m/rad per joint; joint_torque : N m per joint at full pressure, so the
        free curl adds joint_torque / joint_stiffness rad on every joint. With the defaults a
        finger blocks at :data:`BLOCKING_FORCE` (2.7 N), inside the 1-5 N of real pneumatic
        fingers (:data:`BLOCKING_FORCE_RANGE`); a grip on a planar shape presses about 6 N in
        all, and its friction can carry about 0.19 N m of gravity torque, some 60 x the median
        torque that the shapes' weight exerts about an off-centre grasp (README, Limits).
    settle_time : time constant damping / stiffness of a joint (s); sets the joint damping.
    armature : reflected inertia of each joint (kg m²). The links are light and MuJoCo's soft
        contacts sink in proportion to force / effective mass, so a little armature keeps the
        finger from sinking into the object and the step stable.
    link_mass : kg per link. friction : sliding friction of the rubber links (object contacts
        use the object's friction through geom priority, see ``grasplens.sim.scene``).

    The TCP frame's origin is on the palm's centre line, ``tcp_height`` (a straight finger's
    length) in front of the palm face: the lowest plane the fingertips sweep through. Flared at
    rest, a tip moves inwards and down towards that plane while its finger straightens, then
    inwards and up as it curls, so a flat object whose mid-thickness is near the TCP plane is
    met at its edge by tips that are lowest there. +z is the approach direction.
    """

    name: str = "soft_hand"
    palm_radius: float = 0.065
    palm_thickness: float = 0.01
    base_radius: float = 0.05
    n_links: int = 5
    link_length: float = 0.024
    link_width: float = 0.02
    link_thickness: float = 0.014
    rest_angle: float = -0.12
    joint_stiffness: float = 0.4
    joint_torque: float = 0.21
    settle_time: float = 0.05
    armature: float = 1e-4
    link_mass: float = 0.004
    friction: float = 1.0

    #: Seed 000 counts a grasp successful only if all three fingers still touch after the lift.
    min_contact_fingers = 3

    def __post_init__(self) -> None:
        positive = (
            "palm_radius",
            "palm_thickness",
            "base_radius",
            "link_length",
            "link_width",
            "link_thickness",
            "joint_stiffness",
            "joint_torque",
            "settle_time",
            "armature",
            "link_mass",
        )
        check_positive(self, "soft hand", positive)
        if int(self.n_links) != self.n_links or self.n_links < 1:
            raise GripperError(f"soft hand n_links={self.n_links!r}; expected an integer >= 1")
        if not (np.isfinite(self.rest_angle) and abs(self.rest_angle) < np.pi / 4):
            raise GripperError(
                f"soft hand rest_angle={self.rest_angle!r}; expected |angle| < pi/4 rad per joint"
            )
        if not (np.isfinite(self.friction) and self.friction >= 0):
            raise GripperError(f"soft hand friction={self.friction!r}; expected a number >= 0")

    @property
    def preshapes(self) -> tuple[str, ...]:
        return _PRESHAPES

    @property
    def joint_names(self) -> tuple[str, ...]:
        return tuple(f"finger{k}_joint{j}" for k in range(_FINGERS) for j in range(self.n_links))

    @property
    def curl_angle(self) -> float:
        """Joint angle of the free curl at full pressure (rad): rest + torque / stiffness."""
        return self.rest_angle + self.joint_torque / self.joint_stiffness

    @property
    def tcp_height(self) -> float:
        """Height of the TCP above the palm face (m): the length of a straight finger."""
        return float(self.n_links * self.link_length)

    def build(self, spec: mujoco.MjSpec, base: mujoco.MjsBody) -> GripperBuild:
        common = dict(contype=GRIPPER_CONTYPE, conaffinity=GRIPPER_CONAFFINITY, group=GRIPPER_GROUP)
        face = -self.tcp_height
        unit = 1.0 if spec.compiler.degree else np.pi / 180  # joint ranges use the spec's unit
        base.add_geom(
            name="palm",
            type=mujoco.mjtGeom.mjGEOM_CYLINDER,
            size=[self.palm_radius, self.palm_thickness / 2, 0],
            pos=[0, 0, face - self.palm_thickness / 2],
            rgba=[0.3, 0.3, 0.35, 1],
            **common,
        )
        half = [self.link_thickness / 2, self.link_width / 2, self.link_length / 2]
        tendon = spec.add_tendon(name="pressure")
        finger_geoms = []
        for k in range(_FINGERS):
            angle = 2 * np.pi * k / _FINGERS
            heading = angle + np.pi  # local +x points at the centre line
            parent = base.add_body(
                name=f"finger{k}_root",
                pos=[self.base_radius * np.cos(angle), self.base_radius * np.sin(angle), face],
                quat=[np.cos(heading / 2), 0, 0, np.sin(heading / 2)],
            )
            geoms = []
            for j in range(self.n_links):
                link = parent.add_body(
                    name=f"finger{k}_link{j}",
                    pos=[0, 0, 0 if j == 0 else self.link_length],
                    gravcomp=1.0,
                )
                joint = f"finger{k}_joint{j}"
                hinge = link.add_joint(
                    name=joint,
                    type=mujoco.mjtJoint.mjJNT_HINGE,
                    axis=[0, 1, 0],  # +angle tips the link's +z towards local +x (inwards)
                    range=[-60 * unit, 80 * unit],
                    limited=mujoco.mjtLimited.mjLIMITED_TRUE,
                    stiffness=self.joint_stiffness,
                    springref=self.rest_angle / (np.pi / 180) * unit,
                    damping=self.joint_stiffness * self.settle_time,
                    armature=self.armature,
                )
                hard_limits(hinge)
                link.add_geom(
                    name=joint.replace("joint", "link"),
                    type=mujoco.mjtGeom.mjGEOM_BOX,
                    size=half,
                    pos=[0, 0, self.link_length / 2],
                    mass=self.link_mass,
                    condim=4,
                    friction=[self.friction, 0.005, 0.0001],
                    rgba=[0.85, 0.85, 0.8, 1],
                    **common,
                )
                tendon.wrap_joint(joint, 1.0)
                geoms.append(joint.replace("joint", "link"))
                parent = link
            finger_geoms.append(tuple(geoms))
        spec.add_actuator(
            name="pressure",
            target="pressure",
            trntype=mujoco.mjtTrn.mjTRN_TENDON,
            gaintype=mujoco.mjtGain.mjGAIN_FIXED,
            biastype=mujoco.mjtBias.mjBIAS_NONE,
            gainprm=[self.joint_torque] + [0] * 9,  # tendon force = torque on every joint
            ctrlrange=[0.0, 1.0],
            ctrllimited=True,
        )
        return GripperBuild(
            actuators=("pressure",), joints=self.joint_names, finger_geoms=tuple(finger_geoms)
        )

    def open_qpos(self, preshape: str) -> np.ndarray:
        self.check_preshape(preshape)
        return np.full(_FINGERS * self.n_links, self.rest_angle)

    def close_ctrl(self, preshape: str) -> np.ndarray:
        self.check_preshape(preshape)
        return np.ones(1)

    def closed_qpos(self, preshape: str) -> np.ndarray:
        """The free curl at full pressure: stiffness x (q - rest) = torque on every joint.

        Exact at equilibrium because the finger links are gravity-compensated and the curl
        stays inside the joint ranges.
        """
        self.check_preshape(preshape)
        return np.full(_FINGERS * self.n_links, self.curl_angle)

    def opening(self, qpos: np.ndarray) -> float:
        """Diameter of the circle through the three fingertips (m), from their mean radius.

        Negative once the tips have crossed the centre line (the free curl does: fingers pass
        each other, gripper geoms never collide). qpos : (3 n_links,) float, rad, ordered as
        ``GripperBuild.joints``.
        """
        tips = fingertip_positions(self, np.asarray(qpos, dtype=float))
        angles = 2 * np.pi * np.arange(_FINGERS) / _FINGERS
        outward = np.column_stack([np.cos(angles), np.sin(angles)])
        return float(2 * np.mean(np.sum(tips[:, :2] * outward, axis=1)))


def _tip_in_finger(hand: SoftHand, q: np.ndarray) -> tuple[float, float]:
    """(inward, up) position of a fingertip (centre of its end face) from the finger root (m).

    q : (n_links,) float, rad, root to tip.
    """
    heading = np.cumsum(q)
    return (
        float(hand.link_length * np.sin(heading).sum()),
        float(hand.link_length * np.cos(heading).sum()),
    )


def fingertip_positions(hand: SoftHand, qpos: np.ndarray) -> np.ndarray:
    """Centres of the three fingertips' end faces in the TCP frame.

    qpos : (3 n_links,) float, rad, ordered as ``GripperBuild.joints``. Returns (3, 3) float, m.
    """
    out = np.zeros((_FINGERS, 3))
    q = np.asarray(qpos, dtype=float).reshape(_FINGERS, hand.n_links)
    for k in range(_FINGERS):
        angle = 2 * np.pi * k / _FINGERS
        inward, up = _tip_in_finger(hand, q[k])
        out[k, :2] = (hand.base_radius - inward) * np.array([np.cos(angle), np.sin(angle)])
        out[k, 2] = up - hand.tcp_height
    return out


SOFT_HAND = SoftHand()

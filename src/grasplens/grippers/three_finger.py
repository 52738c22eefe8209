"""A three-finger hand like the Schunk SDH-2: 2 DOF per finger, one coupled base rotation.

Finger 0 (the "thumb") stands on the palm's -x side; fingers 1 and 2 stand on the +x side at
y > 0 and y < 0 and turn about axes parallel to the approach axis, in opposite directions, coupled
by an equality constraint into one DOF (7 DOF in all, 8 MuJoCo joints). Each finger has a
proximal and a distal hinge; positive angles bend it towards the palm's centre line. Every finger
joint is closed by a torque-limited position actuator, so a finger blocked by the object presses
with its joint's maximum torque. The preshapes are those of seed 001, Fig. 5. This module builds
the hand; how a trial drives it lives in ``grasplens.sim``.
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

__all__ = ["Preshape", "PRESHAPES", "SDH2", "ThreeFinger", "pad_positions"]


@dataclass(frozen=True)
class Preshape:
    """One preshape: base rotation and (proximal, distal) angles open and at the closing target.

    All angles in degrees; every finger takes the same (proximal, distal) pair. base_rotation 0
    puts fingers 1 and 2 side by side facing the thumb, 60 spaces the three fingers at 120°.
    """

    base_rotation: float
    open: tuple[float, float]
    closed: tuple[float, float]


#: Seed 001, Fig. 5 (top row: open, bottom row: target). In cpar and cparsmall the distal link
#: stays (nearly) parallel to the approach axis, so the pads close like a parallel jaw; the
#: closed targets put the pads' faces within a few millimetres of each other (the fingers pass
#: through each other, gripper geoms never collide), so anything in the hand is met well before
#: the target and squeezed with the full joint torque.
#: Open angles of cparsmall, cball and ccyl: the preshapes of the seed's own simulator
#: (RobWorkSim, rwsimlibs/plugins/SimTaskPlugin.cpp): SDH_BALL and SDH_CYL open every finger at
#: (-1.048, 0.174) rad = (-60°, 10°) with base 1.047 rad and 0; SDH_PAR1, the small parallel
#: preshape, opens at (-0.296, 0.240) rad = (-17°, 13.75°). RobWork's parallel preshapes fold the
#: thumb away and close two fingers; here the thumb closes against the pair (Fig. 5). cpar's
#: (-40°, 40°) is read off Fig. 5. cball's target bends the distal link until the three pads
#: meet on the centre line (37.3° for the default finger; RobWork aims at 20°, which leaves them
#: 9 mm short of the centre), which is where the TCP is. Open pad gaps (thumb pad face to the
#: pair's midpoint): cpar 139 mm, cparsmall 83 mm (a 6.7 cm can fits).
PRESHAPES: dict[str, Preshape] = {
    "cpar": Preshape(0.0, open=(-40.0, 40.0), closed=(9.0, -9.0)),
    "cparsmall": Preshape(0.0, open=(-17.0, 13.75), closed=(9.0, -9.0)),
    "cball": Preshape(60.0, open=(-60.0, 10.0), closed=(0.0, 37.3)),
    "ccyl": Preshape(0.0, open=(-60.0, 10.0), closed=(35.0, 60.0)),
}

_FINGERS = 3
_JOINTS = ("base1_rot", "base2_rot") + tuple(
    f"finger{k}_{j}" for k in range(_FINGERS) for j in ("proximal", "distal")
)
_ACTUATORS = ("base_rot",) + _JOINTS[2:]


@dataclass(frozen=True)
class ThreeFinger(Gripper):
    """Parameters of an SDH-2-like hand (SI units).

    palm_size : (x, y, z) extent of the box palm (m); its +z face carries the finger bases.
    finger_spacing : distance between the three finger axes, on an equilateral triangle (m).
    proximal_length, distal_length : joint-to-joint and joint-to-tip lengths (m).
    link_width, link_thickness : cross-section of the links across and along the bending
        direction (m); the link is centred on the joint axis and the pad adds pad_thickness on
        its inner face.

    Geometry defaults are the SDH-2's, from the collision hulls of RobWorkSim's SDH2 model
    (test/testfiles/devices/SDH2: SchunkHand.wc.xml and geometry/*_hull.stl), the simulator of
    seed 001: finger axes on a 38.105 mm radius (66.0 mm apart); 86.5 mm between the proximal
    and distal axes; the distal hull reaches 68.5 mm past its axis (the finger is 15.5 cm long,
    not 2 x 86.5 mm); both links are about 28 mm wide and their inner face is 14.8 mm from the
    axis (here 19.5 mm link + 5 mm pad; the hull's back is 14 mm from the axis, ours 9.75 mm).
    pad_size : (width, length along the link) of the rubber pads (m), one on the inner face of
        every link (six, as on the SDH-2). pad_thickness (m).
    pad_friction : sliding friction of the pads. Contacts with an object use the object's
        friction (geom priority, see ``grasplens.sim.scene``); this applies to pad-table contacts.
    proximal_torque, distal_torque : maximum joint torques (N m), the SDH-2's 2.1 and 1.4.
    close_speed : joint speed while a finger closes with its torque saturated (rad/s); sets the
        joint damping = torque / speed, so a finger crosses its ~1 rad stroke in ~0.2 s.
    torque_band : position error (rad) at and beyond which a finger actuator gives its full
        torque; sets the actuator gain = torque / torque_band.
    servo_damping : velocity gain of the finger servos (N m s/rad). It acts only inside the
        torque limit, i.e. near the target, so a finger that closes on nothing settles without
        ringing (and the trial's stop test fires ~0.1 s sooner) while closing speed is unchanged.
    finger_armature : reflected rotor inertia on each finger joint (kg m²). MuJoCo's soft
        contacts sink in proportion to force / effective mass, and the bare links are light.
    link_mass : mass of each link (kg).
    base_torque : torque limit of the coupled base rotation, which holds its preshape (N m).

    The TCP frame's origin is on the palm's centre line where the three distal pads meet in the
    closed ``cball`` target (``tcp_height`` in front of the palm face): eq. 2 places it on or near
    the object surface, so the object lies where the hand closes. For the default finger that
    is 112 mm in front of the proximal axes; RobWork's SchunkHand TCP frame is 107.5 mm in front
    of them (Base + 0.15 m, axes at Base + 0.0425 m).
    """

    name: str = "sdh"
    palm_size: tuple[float, float, float] = (0.09, 0.09, 0.04)
    finger_spacing: float = 0.066  # 38.105 mm x sqrt(3) (RobWork F1Base; schunk_description)
    proximal_length: float = 0.0865  # Joint2 to Joint3: 0.086501 m (RobWork SchunkHand.wc.xml)
    distal_length: float = 0.0685  # RobWorkSim SDH2 FingerTip_hull: 68.5 mm past the axis
    link_width: float = 0.028  # FingerMid_hull 27.8 mm, FingerTip_hull 31.5 mm across
    link_thickness: float = 0.0195  # + 5 mm pad: inner face 14.75 mm from the axis (hull 14.8)
    pad_size: tuple[float, float] = (0.02, 0.03)
    pad_thickness: float = 0.005
    pad_friction: float = 1.0
    proximal_torque: float = 2.1
    distal_torque: float = 1.4
    close_speed: float = 6.0
    torque_band: float = 0.1
    servo_damping: float = 0.3
    finger_armature: float = 0.005
    link_mass: float = 0.1
    base_torque: float = 5.0

    def __post_init__(self) -> None:
        scalars = (
            "finger_spacing",
            "proximal_length",
            "distal_length",
            "link_width",
            "link_thickness",
            "pad_thickness",
            "proximal_torque",
            "distal_torque",
            "close_speed",
            "torque_band",
            "servo_damping",
            "finger_armature",
            "link_mass",
            "base_torque",
        )
        check_positive(self, "three-finger hand", scalars)
        for field_name in ("palm_size", "pad_size"):
            value = getattr(self, field_name)
            if not all(np.isfinite(v) and v > 0 for v in value):
                raise GripperError(
                    f"three-finger hand {field_name}={value!r}; expected positive sizes (m)"
                )
        if not (np.isfinite(self.pad_friction) and self.pad_friction >= 0):
            raise GripperError(
                f"three-finger hand pad_friction={self.pad_friction!r}; expected a number >= 0"
            )
        if self.pad_size[1] > self.distal_length:
            raise GripperError(
                f"three-finger hand pad_size={self.pad_size!r} is longer than the distal link "
                f"({self.distal_length} m); expected a pad that fits on the link"
            )

    @property
    def preshapes(self) -> tuple[str, ...]:
        return tuple(PRESHAPES)

    @property
    def base_radius(self) -> float:
        """Distance of each finger axis from the palm's centre line (m)."""
        return self.finger_spacing / np.sqrt(3.0)

    @property
    def pad_offset(self) -> float:
        """Distance along the distal link from its joint to the centre of its pad (m)."""
        margin = min(0.01, self.distal_length - self.pad_size[1])  # pad 1 cm short of the tip
        return self.distal_length - self.pad_size[1] / 2 - margin

    @property
    def tcp_height(self) -> float:
        """Height of the TCP above the palm's face (m): where the closed cball pads meet."""
        q = np.deg2rad(PRESHAPES["cball"].closed)
        return float(_pad_in_finger(self, q[0], q[1])[1])

    def build(self, spec: mujoco.MjSpec, base: mujoco.MjsBody) -> GripperBuild:
        common = dict(contype=GRIPPER_CONTYPE, conaffinity=GRIPPER_CONAFFINITY, group=GRIPPER_GROUP)
        px, py, pz = (s / 2 for s in self.palm_size)
        face = -self.tcp_height
        # Joint ranges are read in the spec's angle unit (degrees unless compiler.degree is off).
        unit = 1.0 if spec.compiler.degree else np.pi / 180
        base.add_geom(
            name="palm",
            type=mujoco.mjtGeom.mjGEOM_BOX,
            size=[px, py, pz],
            pos=[0, 0, face - pz],
            rgba=[0.3, 0.3, 0.35, 1],
            **common,
        )
        hw, ht = self.link_width / 2, self.link_thickness / 2
        pad_half = [self.pad_thickness / 2, self.pad_size[0] / 2, self.pad_size[1] / 2]
        pad_x = ht + self.pad_thickness / 2
        pad_kw = dict(
            type=mujoco.mjtGeom.mjGEOM_BOX,
            size=pad_half,
            friction=[self.pad_friction, 0.005, 0.0001],
            condim=4,
            mass=0.1 * self.link_mass,
            rgba=[0.1, 0.1, 0.1, 1],
            **common,
        )
        finger_geoms = []
        for k, (xy, heading) in enumerate(_finger_bases(self)):
            root = base.add_body(
                name=f"finger{k}_base",
                pos=[xy[0], xy[1], face],
                quat=[np.cos(heading / 2), 0, 0, np.sin(heading / 2)],
                gravcomp=1.0,
            )
            if k > 0:  # fingers 1 and 2 turn in opposite directions about +z
                joint = root.add_joint(
                    name=f"base{k}_rot",
                    type=mujoco.mjtJoint.mjJNT_HINGE,
                    axis=[0, 0, 1.0 if k == 1 else -1.0],
                    range=[0, 90 * unit],
                    limited=mujoco.mjtLimited.mjLIMITED_TRUE,
                    damping=self.base_torque / self.close_speed,
                    armature=self.finger_armature,
                )
                hard_limits(joint)
                root.add_geom(  # the knuckle that turns: also gives the body its inertia
                    name=f"finger{k}_knuckle",
                    type=mujoco.mjtGeom.mjGEOM_CYLINDER,
                    size=[hw, 0.005, 0],
                    pos=[0, 0, 0.005],
                    contype=0,
                    conaffinity=0,
                    group=GRIPPER_GROUP,
                    mass=0.5 * self.link_mass,
                )
            geoms = []
            parent = root
            for j, (part, length, torque) in enumerate(
                (
                    ("proximal", self.proximal_length, self.proximal_torque),
                    ("distal", self.distal_length, self.distal_torque),
                )
            ):
                link = parent.add_body(
                    name=f"finger{k}_{part}_link",
                    pos=[0, 0, 0 if j == 0 else self.proximal_length],
                    gravcomp=1.0,
                )
                joint = link.add_joint(
                    name=f"finger{k}_{part}",
                    type=mujoco.mjtJoint.mjJNT_HINGE,
                    axis=[0, 1, 0],  # +angle tips the link's +z towards local +x (inwards)
                    range=[-90 * unit, 90 * unit],
                    limited=mujoco.mjtLimited.mjLIMITED_TRUE,
                    damping=torque / self.close_speed,
                    armature=self.finger_armature,
                )
                hard_limits(joint)
                link.add_geom(
                    name=f"finger{k}_{part}",
                    type=mujoco.mjtGeom.mjGEOM_BOX,
                    size=[ht, hw, length / 2],
                    pos=[0, 0, length / 2],
                    mass=self.link_mass,
                    rgba=[0.6, 0.6, 0.65, 1],
                    **common,
                )
                centre = length / 2 if j == 0 else self.pad_offset
                link.add_geom(name=f"finger{k}_{part}_pad", pos=[pad_x, 0, centre], **pad_kw)
                geoms += [f"finger{k}_{part}", f"finger{k}_{part}_pad"]
                parent = link
            finger_geoms.append(tuple(geoms))

        eq = spec.add_equality(
            name="base_coupling",
            type=mujoco.mjtEq.mjEQ_JOINT,
            objtype=mujoco.mjtObj.mjOBJ_JOINT,
            name1="base2_rot",
            name2="base1_rot",
            solref=[0.005, 1.0],
        )
        eq.data = [0, 1, 0, 0, 0] + [0] * 7  # base2 = base1 (polynomial coefficients)
        _position_actuator(spec, "base_rot", "base1_rot", self.base_torque, 0.02, 0.0)
        for k in range(_FINGERS):
            for part, torque in (
                ("proximal", self.proximal_torque),
                ("distal", self.distal_torque),
            ):
                joint = f"finger{k}_{part}"
                _position_actuator(spec, joint, joint, torque, self.torque_band, self.servo_damping)
        return GripperBuild(actuators=_ACTUATORS, joints=_JOINTS, finger_geoms=tuple(finger_geoms))

    def _qpos(self, base_deg: float, finger_deg: tuple[float, float]) -> np.ndarray:
        base = np.deg2rad(base_deg)
        return np.concatenate([[base, base], np.tile(np.deg2rad(finger_deg), _FINGERS)])

    def open_qpos(self, preshape: str) -> np.ndarray:
        p = PRESHAPES[self.check_preshape(preshape)]
        return self._qpos(p.base_rotation, p.open)

    def close_ctrl(self, preshape: str) -> np.ndarray:
        return self.closed_qpos(preshape)[1:]

    def closed_qpos(self, preshape: str) -> np.ndarray:
        p = PRESHAPES[self.check_preshape(preshape)]
        return self._qpos(p.base_rotation, p.closed)

    def opening(self, qpos: np.ndarray) -> float:
        """Distance from the thumb's distal pad to the midpoint of the other two (m).

        Measured between the pads' contact-face centres: in cpar, cparsmall and ccyl the gap
        across which the thumb closes on the two fingers beside each other (about 0 closed); in
        cball 1.5 x the radius of the circle the pads lie on.
        qpos : (8,) float, rad, ordered as ``GripperBuild.joints``.
        """
        pads = pad_positions(self, np.asarray(qpos, dtype=float))
        return float(np.linalg.norm(pads[0] - (pads[1] + pads[2]) / 2))


def _position_actuator(
    spec: mujoco.MjSpec, name: str, joint: str, torque: float, band: float, kv: float
) -> None:
    """A torque-limited position servo on a hinge (torque N m, band rad, kv N m s/rad)."""
    # Gain torque/band: beyond `band` rad from the target the force limit, not the position
    # error, sets the torque, as with a current-limited servo. ctrl is in radians whatever the
    # spec's angle unit (MuJoCo does not convert ctrlrange).
    kp = torque / band
    spec.add_actuator(
        name=name,
        target=joint,
        trntype=mujoco.mjtTrn.mjTRN_JOINT,
        gaintype=mujoco.mjtGain.mjGAIN_FIXED,
        biastype=mujoco.mjtBias.mjBIAS_AFFINE,
        gainprm=[kp] + [0] * 9,
        biasprm=[0, -kp, -kv] + [0] * 7,
        ctrlrange=[-np.pi / 2, np.pi / 2],
        ctrllimited=True,
        forcerange=[-torque, torque],
        forcelimited=True,
    )


def _finger_bases(hand: ThreeFinger) -> list[tuple[np.ndarray, float]]:
    """(xy position in the TCP frame (m), heading of the bending direction (rad)) per finger at
    base rotation 0: the thumb at -x bending towards +x, fingers 1 and 2 at +x bending towards -x.
    """
    r = hand.base_radius
    out = []
    for k, angle in enumerate((np.pi, np.pi / 3, -np.pi / 3)):
        xy = r * np.array([np.cos(angle), np.sin(angle)])
        out.append((xy, 0.0 if k == 0 else np.pi))
    return out


def _pad_in_finger(
    hand: ThreeFinger, proximal: np.ndarray | float, distal: np.ndarray | float
) -> tuple[np.ndarray, np.ndarray]:
    """(inward, up) position of the distal pad's face centre from the finger base (m).

    proximal, distal : (...) float, rad.
    """
    tip = proximal + distal
    s, t = hand.pad_offset, hand.link_thickness / 2 + hand.pad_thickness
    inward = hand.proximal_length * np.sin(proximal) + s * np.sin(tip) + t * np.cos(tip)
    up = hand.proximal_length * np.cos(proximal) + s * np.cos(tip) - t * np.sin(tip)
    return inward, up


def pad_positions(hand: ThreeFinger, qpos: np.ndarray) -> np.ndarray:
    """Face centres of the three distal pads in the TCP frame.

    qpos : (8,) float, rad, ordered as ``GripperBuild.joints``. Returns (3, 3) float, m.
    """
    out = np.zeros((_FINGERS, 3))
    for k, (xy, heading) in enumerate(_finger_bases(hand)):
        turn = 0.0 if k == 0 else (qpos[0] if k == 1 else -qpos[1])
        inward, up = _pad_in_finger(hand, qpos[2 + 2 * k], qpos[3 + 2 * k])
        direction = np.array([np.cos(heading + turn), np.sin(heading + turn)])
        out[k, :2] = xy + inward * direction
        out[k, 2] = up - hand.tcp_height
    return out


SDH2 = ThreeFinger()

"""Joint limits of the built-in grippers are hard stops: a closing hand never passes them."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from grasplens.grippers import PG70, SDH2, SOFT_HAND, SoftHand, ThreeFinger, get_gripper
from grasplens.objects import load_object
from grasplens.sim import build_scene, parse_context

TIP_TOLERANCE = 0.0005  # m: how far past a limit a fingertip may end

_GRIPPERS = {
    "parallel_jaw": PG70,
    "sdh": SDH2,
    "soft_hand": SOFT_HAND,
    # Full pressure curls this soft hand's joints to 2.4 rad, far past their 80° stop.
    "soft_hand_strong": get_gripper("soft_hand", joint_torque=1.0),
}
_CASES = [(name, p) for name, g in _GRIPPERS.items() for p in g.preshapes]


def _lever(gripper) -> float | None:
    """Distance from a finger joint to the farthest fingertip (m); None for the jaw's slides."""
    if isinstance(gripper, ThreeFinger):
        return gripper.proximal_length + gripper.distal_length
    if isinstance(gripper, SoftHand):
        return gripper.n_links * gripper.link_length
    return None


@pytest.fixture(scope="module")
def sphere():
    return load_object("sphere:0.004")


def _close_on_nothing(scene, preshape: str) -> np.ndarray:
    """Close the open preshape 1 m away from the object for 0.5 s; the joint positions."""
    m, d = scene.model, scene.data
    mujoco.mj_resetData(m, d)
    m.body_pos[scene.tcp_body] = [0.0, 0.0, 1.0]
    d.qpos[scene.joint_qpos] = scene.gripper.open_qpos(preshape)
    d.ctrl[scene.actuators] = scene.gripper.close_ctrl(preshape)
    mujoco.mj_step(m, d, int(round(0.5 / m.opt.timestep)))
    return d.qpos[scene.joint_qpos].copy()


@pytest.mark.parametrize(("name", "preshape"), _CASES)
def test_closing_on_nothing_stops_at_the_joint_limits(sphere, name, preshape):
    gripper = _GRIPPERS[name]
    lever = _lever(gripper)
    scene = build_scene(sphere, gripper, parse_context("free_float"))
    q = _close_on_nothing(scene, preshape)
    m = scene.model
    joints = [int(np.flatnonzero(m.jnt_qposadr == a)[0]) for a in scene.joint_qpos]
    low, high = m.jnt_range[joints].T
    past = np.maximum(q - high, low - q)  # > 0: past a limit (m or rad)
    tip = past if lever is None else past * lever
    assert tip.max() <= TIP_TOLERANCE, f"joint {m.joint(joints[int(np.argmax(tip))]).name}"


def test_the_jaw_closed_on_nothing_ends_with_its_pads_touching(sphere):
    scene = build_scene(sphere, PG70, parse_context("free_float"))
    q = _close_on_nothing(scene, "c0")
    # The pads meet at opening 0: they neither stop short nor pass through each other.
    assert -TIP_TOLERANCE <= PG70.opening(q) <= TIP_TOLERANCE

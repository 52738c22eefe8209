"""The soft three-finger hand: compiles, curls to its free-curl target, is compliant, lifts flat
shapes from a table when all three fingers hold them."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from numpy.testing import assert_allclose

from grasplens.errors import GripperError
from grasplens.geometry.se3 import SE3
from grasplens.grippers.soft_hand import (
    BLOCKING_FORCE,
    BLOCKING_FORCE_RANGE,
    SOFT_HAND,
    SoftHand,
    fingertip_positions,
)
from grasplens.objects import load_object
from grasplens.sim import build_scene, parse_context, run_trial
from grasplens.sim.top_down import TopDownSampler


@pytest.fixture(scope="module")
def triangle_scene():
    obj = load_object("triangle")
    return obj, build_scene(obj, SOFT_HAND, parse_context("table:0"))


@pytest.fixture(scope="module")
def star_scene():
    obj = load_object("star")
    return obj, build_scene(obj, SOFT_HAND, parse_context("table:0"))


def _free_curl(scene, seconds=0.6):
    """Close the hand far above everything; return the joint angles it settles at (rad)."""
    m, d = scene.model, scene.data
    mujoco.mj_resetData(m, d)
    m.body_pos[scene.tcp_body] = [0.0, 0.0, 1.0]
    m.body_quat[scene.tcp_body] = [0.0, 1.0, 0.0, 0.0]  # approach straight down
    d.qpos[scene.joint_qpos] = SOFT_HAND.open_qpos("open")
    d.ctrl[scene.actuators] = SOFT_HAND.close_ctrl("open")
    mujoco.mj_step(m, d, int(seconds / m.opt.timestep))
    return d.qpos[scene.joint_qpos].copy()


def _top_down(obj, scene, yaw_deg):
    """The TCP centred over the footprint, approach down, turned by yaw (object frame)."""
    yaw = np.deg2rad(yaw_deg)
    sampler = TopDownSampler((0.0, 0.0), (yaw, yaw), pose_world_obj=scene.pose_world_obj)
    h = sampler.sample(obj.mesh, 0, [0])
    return SE3(tuple(h.pos[0]), tuple(h.quat[0]))


def test_builds_one_pressure_actuator_on_every_finger_joint(triangle_scene):
    _, scene = triangle_scene
    m = scene.model
    assert len(scene.actuators) == 1 and scene.n_fingers == 3
    assert len(scene.joint_qpos) == 3 * SOFT_HAND.n_links
    assert_allclose(m.jnt_stiffness[m.dof_jntid[scene.joint_dof]], SOFT_HAND.joint_stiffness)
    assert_allclose(m.qpos_spring[scene.joint_qpos], SOFT_HAND.rest_angle)
    assert SOFT_HAND.min_contact_fingers == 3
    assert SOFT_HAND.preshapes == ("open",)


def test_closing_on_nothing_curls_every_finger_to_the_closed_target(triangle_scene):
    _, scene = triangle_scene
    q = _free_curl(scene)
    assert_allclose(q, SOFT_HAND.closed_qpos("open"), atol=0.01)
    per_finger = q.reshape(3, -1)
    assert_allclose(per_finger, per_finger[[1, 2, 0]], atol=1e-4)  # the fingers are symmetric
    assert SOFT_HAND.opening(q) < 0 < SOFT_HAND.opening(SOFT_HAND.open_qpos("open"))


def test_open_fingertips_sit_on_a_circle_wider_than_the_shapes():
    tips = fingertip_positions(SOFT_HAND, SOFT_HAND.open_qpos("open"))
    radii = np.linalg.norm(tips[:, :2], axis=1)
    assert_allclose(radii, radii[0], atol=1e-12)
    assert_allclose(SOFT_HAND.opening(SOFT_HAND.open_qpos("open")), 2 * radii[0])
    assert 2 * radii[0] > 0.15  # the 12 cm star fits between the open tips
    straight = fingertip_positions(SOFT_HAND, np.zeros(3 * SOFT_HAND.n_links))
    assert_allclose(straight[:, 2], 0.0, atol=1e-12)  # the TCP plane: lowest tip sweep


@pytest.mark.parametrize(("fixture", "yaw"), [("triangle_scene", 80.0), ("star_scene", 0.0)])
def test_grasp_from_above_lifts_a_flat_shape(request, fixture, yaw):
    obj, scene = request.getfixturevalue(fixture)
    result = run_trial(scene, _top_down(obj, scene, yaw), "open")
    assert result.outcome == "success", result.reason
    assert set(result.contact_finger.tolist()) == {0, 1, 2}


def test_fingers_give_way_around_the_object(star_scene):
    obj, scene = star_scene
    result = run_trial(scene, _top_down(obj, scene, 0.0), "open")
    held = scene.data.qpos[scene.joint_qpos]
    assert result.outcome == "success"
    # Blocked by the star, the fingers stop far short of the free curl...
    assert np.abs(held - SOFT_HAND.closed_qpos("open")).max() > 0.1
    # ...and not as a rigid finger would: the links bend by different angles.
    assert np.ptp(held.reshape(3, -1), axis=1).min() > 0.05


@pytest.mark.parametrize(
    ("kwargs", "expected"),
    [
        ({"joint_stiffness": 0.0}, "joint_stiffness=0.0"),
        ({"n_links": 0}, "n_links=0"),
        ({"rest_angle": 1.0}, "rest_angle=1.0"),
        ({"friction": -1.0}, "friction=-1.0"),
    ],
)
def test_bad_parameters_are_refused_by_name(kwargs, expected):
    with pytest.raises(GripperError, match=expected):
        SoftHand(**kwargs)


def test_unknown_preshape_lists_the_choices():
    with pytest.raises(GripperError, match="expected one of open"):
        SOFT_HAND.close_ctrl("pinch")


def _blocking_force(hand: SoftHand, seconds: float = 1.0) -> float:
    """Tip force (N) of finger 0 at full pressure against a fixed wall at its rest pose."""
    spec = mujoco.MjSpec()
    spec.option.timestep = 0.001
    build = hand.build(spec, spec.worldbody.add_body(name="base"))
    tip = fingertip_positions(hand, hand.open_qpos("open"))[0]  # finger 0 bends towards -x
    inner_x = tip[0] - hand.link_thickness / 2 * np.cos(hand.n_links * hand.rest_angle)
    half = [0.005, 0.02, 0.003]  # a wall that only the last link can reach
    spec.worldbody.add_geom(
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=half,
        pos=[inner_x - half[0] - 2e-4, 0.0, tip[2] - half[2]],
    )
    m = spec.compile()
    d = mujoco.MjData(m)
    for name in build.joints:
        d.qpos[m.joint(name).qposadr] = hand.rest_angle
    d.ctrl[:] = 1.0
    mujoco.mj_step(m, d, int(seconds / m.opt.timestep))
    total, wrench = np.zeros(3), np.zeros(6)
    for i in range(d.ncon):
        mujoco.mj_contactForce(m, d, i, wrench)
        total += d.contact[i].frame.reshape(3, 3).T @ wrench[:3]
    return float(np.linalg.norm(total))


def test_a_finger_blocks_at_its_documented_force_inside_real_soft_fingers_range():
    force = _blocking_force(SOFT_HAND)
    assert_allclose(force, BLOCKING_FORCE, rtol=0.1)
    low, high = BLOCKING_FORCE_RANGE
    assert low <= force <= high
    # The force comes from the pressure: half the torque, clearly less force.
    weaker = _blocking_force(SoftHand(joint_torque=SOFT_HAND.joint_torque / 2))
    assert weaker < 0.7 * force

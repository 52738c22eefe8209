"""The Panda + three-finger hand model: its kinematics are Franka's DH chain, the hand rides on
the flange, the table is where the module says, and contacts with it are found."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from numpy.testing import assert_allclose

from grasplens.errors import GripperError
from grasplens.geometry.se3 import SE3
from grasplens.planning.arm import (
    DEFAULT_BASE_POSE,
    FLANGE_OFFSET,
    PANDA_DH,
    PANDA_Q_MAX,
    PANDA_Q_MIN,
    PANDA_READY,
    build_arm,
)
from grasplens.planning.kinematics import table_contacts, tcp_pose


@pytest.fixture(scope="module")
def arm():
    return build_arm()


def _dh_flange(q: np.ndarray) -> np.ndarray:
    """T_base_flange (4, 4) from the modified DH table, by matrices (independent of MuJoCo)."""

    def rot_x(a):
        c, s = np.cos(a), np.sin(a)
        return np.array([[1, 0, 0, 0], [0, c, -s, 0], [0, s, c, 0], [0, 0, 0, 1]])

    def rot_z(t):
        c, s = np.cos(t), np.sin(t)
        return np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]])

    def trans(x, z):
        m = np.eye(4)
        m[0, 3], m[2, 3] = x, z
        return m

    t = np.eye(4)
    for (a, d, alpha), theta in zip(PANDA_DH, q, strict=True):
        t = t @ rot_x(alpha) @ trans(a, 0) @ rot_z(theta) @ trans(0, d)
    return t @ trans(0, FLANGE_OFFSET)


def test_the_joints_have_frankas_limits_and_the_flange_is_where_the_dh_table_puts_it(arm) -> None:
    m, d = arm.model, arm.data
    assert_allclose(m.jnt_range[arm.joint_ids], np.stack([PANDA_Q_MIN, PANDA_Q_MAX], axis=1))
    flange = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "panda_flange")
    base = DEFAULT_BASE_POSE.as_matrix()
    rng = np.random.default_rng(3)
    for q in [np.zeros(7), PANDA_READY, *rng.uniform(PANDA_Q_MIN, PANDA_Q_MAX, (5, 7))]:
        tcp_pose(arm, q)
        expected = base @ _dh_flange(q)
        assert_allclose(d.xpos[flange], expected[:3, 3], atol=1e-12)
        assert_allclose(d.xmat[flange].reshape(3, 3), expected[:3, :3], atol=1e-12)
    # Franka's zero pose: the flange 0.088 m in front of the base axis, 0.926 m up.
    assert_allclose(
        base @ _dh_flange(np.zeros(7)) @ [0, 0, 0, 1], [-0.462, 0, 0.926, 1], atol=1e-12
    )


def test_the_hand_rides_on_the_flange_with_its_palm_behind_the_tcp(arm) -> None:
    m, d = arm.model, arm.data
    palm = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "palm")
    flange = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "panda_flange")
    half = arm.hand.palm_size[2] / 2
    for q in (PANDA_READY, np.random.default_rng(0).uniform(PANDA_Q_MIN, PANDA_Q_MAX)):
        pose = tcp_pose(arm, q)
        rot = pose.rotation
        # the palm's back face on the flange, its centre tcp_height + half its thickness behind
        # the TCP along the approach axis, every axis the flange's
        back = pose.translation - (arm.hand.tcp_height + 2 * half) * rot[:, 2]
        assert_allclose(back, d.xpos[flange], atol=1e-12)
        assert_allclose(rot, d.xmat[flange].reshape(3, 3), atol=1e-12)
        centre = pose.translation - (arm.hand.tcp_height + half) * rot[:, 2]
        assert_allclose(d.geom_xpos[palm], centre, atol=1e-12)
    assert len(arm.hand_qpos_adr) == 8 and len(arm.hand_qpos) == 8


def test_the_model_steps_and_the_ready_pose_touches_nothing(arm) -> None:
    data = mujoco.MjData(arm.model)
    data.qpos[arm.qpos_adr] = PANDA_READY
    for _ in range(10):
        mujoco.mj_step(arm.model, data)
    assert np.all(np.isfinite(data.qpos))
    assert table_contacts(arm, PANDA_READY) == ()


def test_an_arm_bent_down_into_the_table_reports_the_touching_geoms(arm) -> None:
    q = PANDA_READY.copy()
    q[1] = 1.7  # shoulder pitched forward: the forearm goes through the table top
    hits = table_contacts(arm, q)
    assert hits and any(name.startswith("panda_link") for name in hits)
    assert set(hits) <= {arm.geom_name(g) for g in arm.collision_geoms}


def test_the_base_can_be_placed_elsewhere() -> None:
    moved = build_arm(pose_world_base=SE3(pos=(-0.55, 0.3, 0.0)))
    assert_allclose(
        tcp_pose(moved, PANDA_READY).translation - tcp_pose(build_arm(), PANDA_READY).translation,
        [0, 0.3, 0],
        atol=1e-12,
    )


def test_a_preshape_the_hand_does_not_have_is_refused_by_name() -> None:
    with pytest.raises(GripperError, match="'pinch'"):
        build_arm(preshape="pinch")

"""The PG 70-like parallel jaw: geometry, closing without an object, parameter errors."""

from __future__ import annotations

import dataclasses
import re

import mujoco
import numpy as np
import pytest

from grasplens.errors import GripperError
from grasplens.grippers import GRIPPERS, PG70, ParallelJaw, get_gripper
from grasplens.objects import load_object
from grasplens.sim import build_scene, parse_context


@pytest.fixture(scope="module")
def scene():
    return build_scene(load_object("sphere"), PG70, parse_context("free_float"))


def _pad_gap(scene) -> float:
    m, d = scene.model, scene.data
    pads = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, f"finger{i}_pad") for i in (0, 1)]
    half_t = m.geom_size[pads[0], 0]
    rot = d.xmat[scene.tcp_body].reshape(3, 3)
    x = [(rot.T @ (d.geom_xpos[p] - d.xpos[scene.tcp_body]))[0] for p in pads]
    return abs(x[0] - x[1]) - 2 * half_t


def _reset_far(scene):
    m, d = scene.model, scene.data
    mujoco.mj_resetData(m, d)
    m.body_pos[scene.tcp_body] = [0.0, 0.0, 0.5]  # nowhere near the object
    d.qpos[scene.joint_qpos] = PG70.open_qpos("c0")
    mujoco.mj_forward(m, d)


def test_open_gripper_is_68_mm_between_pads(scene):
    _reset_far(scene)
    np.testing.assert_allclose(_pad_gap(scene), 0.068, atol=1e-9)
    assert PG70.opening(scene.data.qpos[scene.joint_qpos]) == pytest.approx(0.068)


def test_closing_on_nothing_reaches_the_closed_target_symmetrically(scene):
    _reset_far(scene)
    m, d = scene.model, scene.data
    d.ctrl[scene.actuators] = PG70.close_ctrl("c0")
    mujoco.mj_step(m, d, 250)  # 0.5 s
    q = d.qpos[scene.joint_qpos]
    np.testing.assert_allclose(q, PG70.closed_qpos("c0"), atol=2e-3)
    np.testing.assert_allclose(q[0], q[1], atol=5e-4)  # one DOF: the fingers are coupled
    assert _pad_gap(scene) < 0.004


def test_pads_are_about_2_by_3_cm_with_rubber_friction(scene):
    m = scene.model
    pad = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "finger0_pad")
    np.testing.assert_allclose(2 * m.geom_size[pad, 1:], [0.02, 0.03])
    assert m.geom_friction[pad, 0] >= 0.8


def test_registry_and_overrides():
    assert GRIPPERS["parallel_jaw"] is PG70
    g = get_gripper("parallel_jaw", grip_force=40.0)
    assert isinstance(g, ParallelJaw) and g.grip_force == 40.0
    assert PG70.preshapes == ("c0",)


def test_unknown_gripper_lists_the_known_ones():
    with pytest.raises(GripperError, match="unknown gripper 'pg99'; expected one of parallel_jaw"):
        get_gripper("pg99")


@pytest.mark.parametrize(
    ("name", "overrides", "message"),
    [
        (
            "parallel_jaw",
            {"grip_force": 40.0, "finger_length": 0.1},
            "gripper 'parallel_jaw' has no parameter 'finger_length'; expected some of "
            "max_opening, grip_force,",
        ),
        ("parallel_jaw", {"grip_force": "40"}, "parallel jaw grip_force='40'; expected a positive"),
        (
            "soft_hand",
            {"rest_angle": "wide"},
            "gripper 'soft_hand': a value in {'rest_angle': 'wide'} has the wrong type; expected "
            "numbers",
        ),
    ],
    ids=["unknown_name", "string_value", "value_the_checks_cannot_compare"],
)
def test_get_gripper_names_the_override_it_cannot_apply(name, overrides, message):
    with pytest.raises(GripperError, match=re.escape(message)):
        get_gripper(name, **overrides)


def test_unknown_preshape_lists_the_known_ones():
    with pytest.raises(GripperError, match="no preshape 'cball'; expected one of c0"):
        PG70.open_qpos("cball")


@pytest.mark.parametrize("field", ["max_opening", "grip_force", "close_speed", "finger_mass"])
@pytest.mark.parametrize("value", [0.0, -1.0, float("nan")])
def test_non_positive_parameters_are_refused(field, value):
    with pytest.raises(GripperError, match=f"{field}="):
        dataclasses.replace(PG70, **{field: value})


@pytest.mark.parametrize(
    ("field", "value", "bound"),
    [("grip_force", 1e300, "10000 N"), ("grip_force", 20_000.0, "10000 N"),
     ("max_opening", 5.0, "1 m"), ("close_speed", 50.0, "10 m/s")],
)  # fmt: skip
def test_parameters_beyond_any_real_jaw_are_refused_with_the_bound(field, value, bound):
    expected = f"parallel jaw {field}={value!r}; expected a positive number up to {bound}"
    with pytest.raises(GripperError, match=re.escape(expected)):
        dataclasses.replace(PG70, **{field: value})


def test_other_grippers_parameters_are_bounded_too():
    from grasplens.grippers import get_gripper

    with pytest.raises(GripperError, match=re.escape("proximal_torque=1e+300; expected a posi")):
        get_gripper("sdh", proximal_torque=1e300)
    assert get_gripper("sdh", proximal_torque=20.0).config()["proximal_torque"] == 20.0

"""Executing a power grasp: a side grasp on a standing cylinder lifts it, a grasp beside the
object closes on air, and the seed's measure tells the two apart."""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

from grasplens.errors import PlanningError  # noqa: E402
from grasplens.geometry.se3 import SE3  # noqa: E402
from grasplens.grippers import SDH2  # noqa: E402
from grasplens.planning import build_arm, execute_grasp, plan_power_grasp  # noqa: E402
from grasplens.planning.session import standing_context  # noqa: E402
from grasplens.sim.scene import build_scene  # noqa: E402

RADIUS, HEIGHT = 0.04, 0.18
# The side facing the arm (its base is at x = -0.55 m), half-way up.
POINT = np.array([-RADIUS, 0.0, HEIGHT / 2])
NORMAL = np.array([-1.0, 0.0, 0.0])


@pytest.fixture(scope="module")
def world():
    obj, context, _ = standing_context(f"cylinder:{RADIUS}x{HEIGHT}")
    return build_scene(obj, SDH2, context), build_arm()


@pytest.fixture(scope="module")
def side_pose(world):
    scene, arm = world
    pose, notes = plan_power_grasp(scene, arm, POINT, NORMAL, np.random.default_rng(0))
    assert pose is not None, notes
    return pose


def test_side_grasp_on_a_cylinder_is_planned_palm_facing_the_surface(side_pose):
    z = side_pose.pose_world_tcp.rotation[:, 2]
    np.testing.assert_allclose(z, -NORMAL, atol=1e-9)
    palm = np.asarray(side_pose.pose_world_tcp.pos) - SDH2.tcp_height * z
    np.testing.assert_allclose(palm, POINT + side_pose.gap * NORMAL, atol=1e-9)
    assert side_pose.manipulability > 0


def test_side_grasp_on_a_cylinder_lifts_it(world, side_pose):
    scene, _ = world
    result = execute_grasp(scene, side_pose.pose_world_tcp, 400)
    assert result.outcome == "success" and result.lifted and result.score == 1.0
    assert result.reason is None
    np.testing.assert_allclose(result.joints_commanded, SDH2.closed_qpos("ccyl"))
    assert result.measure == pytest.approx(result.deviation / 400)


def test_the_trial_inside_is_the_simulators_own(world, side_pose):
    from grasplens.sim.trial import run_trial

    scene, _ = world
    result = execute_grasp(scene, side_pose.pose_world_tcp, 400)
    alone = run_trial(scene, scene.pose_world_obj.inverse() @ side_pose.pose_world_tcp, "ccyl")
    assert (alone.outcome, alone.steps, alone.finger_opening) == (
        result.trial.outcome,
        result.trial.steps,
        result.trial.finger_opening,
    )


def test_a_grasp_beside_the_object_closes_on_air_and_fails(world, side_pose):
    scene, _ = world
    pose = side_pose.pose_world_tcp
    away = SE3(pos=tuple(np.asarray(pose.pos) + (0.0, 0.35, 0.0)), quat=pose.quat)
    result = execute_grasp(scene, away, 400)
    assert not result.lifted and result.score == 0.0
    assert result.outcome == "failure_missed"
    assert result.reason


def test_the_measure_is_larger_when_the_object_blocks_the_fingers(world, side_pose):
    scene, _ = world
    pose = side_pose.pose_world_tcp
    blocked = execute_grasp(scene, pose, 400)
    away = SE3(pos=tuple(np.asarray(pose.pos) + (0.0, 0.35, 0.0)), quat=pose.quat)
    free = execute_grasp(scene, away, 400)
    assert free.deviation < 0.05  # rad: the fingers reach their target in free air
    assert blocked.deviation > 0.5
    assert blocked.measure > 10 * free.measure


def test_an_open_hand_inside_the_object_is_a_collision_not_a_measure(world, side_pose):
    scene, _ = world
    pose = side_pose.pose_world_tcp
    inside = SE3(pos=tuple(np.asarray(pose.pos) + 0.1 * (-NORMAL)), quat=pose.quat)
    result = execute_grasp(scene, inside, 400)
    assert result.outcome == "object_collision" and not result.lifted
    assert np.isnan(result.deviation) and np.isnan(result.joints_reached).all()


@pytest.mark.parametrize("n_region", [0, -3, 2.5, True])
def test_execute_grasp_rejects_a_region_size_that_is_not_a_count(world, side_pose, n_region):
    scene, _ = world
    with pytest.raises(PlanningError, match="n_region"):
        execute_grasp(scene, side_pose.pose_world_tcp, n_region)


def test_plan_power_grasp_rejects_a_bad_point(world):
    scene, arm = world
    with pytest.raises(PlanningError, match="point"):
        plan_power_grasp(scene, arm, [0.0, np.nan, 0.0], NORMAL, np.random.default_rng(0))


def test_plan_power_grasp_rejects_bad_gaps(world):
    scene, arm = world
    for gaps in ((), (-0.01,)):
        with pytest.raises(PlanningError, match="gaps"):
            plan_power_grasp(scene, arm, POINT, NORMAL, np.random.default_rng(0), gaps=gaps)


def test_a_point_under_the_table_is_not_planned(world):
    scene, arm = world
    pose, notes = plan_power_grasp(
        scene, arm, np.array([0.0, 0.0, -0.3]), np.array([0.0, 0.0, -1.0]),
        np.random.default_rng(0), m=2,
    )  # fmt: skip
    assert pose is None and len(notes) == 2

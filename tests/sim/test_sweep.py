"""Seed 003's parameter space: the samples, the mapping onto the simulator, the shake, and the
physical trends a small sweep shows."""

from __future__ import annotations

import re

import numpy as np
import pytest
from numpy.testing import assert_allclose

from grasplens.errors import ConfigError, GripperError
from grasplens.objects import load_object
from grasplens.sim.scene import Shake
from grasplens.sim.sweep import (
    OBJECT_TYPES,
    PAPER_X,
    PAPER_Y,
    SWEEP_SHAKE,
    SweepSpace,
    approach_pose,
    run_sample,
    sweep_object,
    sweep_samples,
)

CYLINDER_SMOOTH = OBJECT_TYPES.index("no_handle_smooth")


def test_samples_depend_on_seed_and_id_only():
    whole = sweep_samples(7, np.arange(40))
    part = sweep_samples(7, np.array([33, 5, 12]))
    for name in ("x", "y", "force", "angle", "object_type", "offset_x_m", "force_value"):
        assert_allclose(getattr(part, name), getattr(whole, name)[[33, 5, 12]], rtol=0, atol=0)
    other = sweep_samples(8, np.arange(40))
    assert not np.array_equal(other.x, whole.x)


def test_samples_cover_the_papers_ranges():
    s = sweep_samples(0, np.arange(4000))
    assert PAPER_X[0] <= s.x.min() and s.x.max() <= PAPER_X[1]
    assert PAPER_Y[0] <= s.y.min() and s.y.max() <= PAPER_Y[1]
    assert 0 <= s.angle.min() and s.angle.max() <= 3
    assert set(s.force.tolist()) == set(range(1, 11))
    assert s.object_type.dtype == np.int8
    np.testing.assert_array_equal(s.object_type, np.arange(4000) % 4)
    # Levels equally likely: each near 10 % of 4000.
    counts = np.bincount(s.force, minlength=11)[1:]
    assert counts.min() > 320 and counts.max() < 480


def test_mapping_is_linear_with_the_range_centre_on_the_axis():
    space = SweepSpace(offset_range=0.02, force_range=(2.0, 20.0))
    assert_allclose(space.force_value(np.array([1, 10, 5])), [2.0, 20.0, 10.0])
    s = sweep_samples(0, np.arange(200), space)
    expected_x = 0.02 * (2 * (s.x - PAPER_X[0]) / (PAPER_X[1] - PAPER_X[0]) - 1)
    assert_allclose(s.offset_x_m, expected_x, atol=1e-15)
    assert np.abs(s.offset_y_m).max() <= 0.02
    assert_allclose(s.force_value, 2.0 + 2.0 * (s.force - 1), atol=1e-12)


@pytest.mark.parametrize(
    ("angle", "approach"),
    [(0.0, (1, 0, 0)), (np.pi / 2, (0, 0, -1)), (3.0, (np.cos(3.0), 0, -np.sin(3.0)))],
)
def test_angle_is_the_approach_from_horizontal_with_fingers_closing_along_y(angle, approach):
    from grasplens.geometry.se3 import quat_to_matrix

    _, quat = approach_pose(0.0, 0.0, angle, 0.05)
    rot = quat_to_matrix(quat[None])[0]
    assert_allclose(rot[:, 2], approach, atol=1e-12)
    assert_allclose(rot[:, 0], (0, 1, 0), atol=1e-12)


def test_objects_fit_the_jaw_and_weigh_the_same():
    mug, cylinder = sweep_object(0), sweep_object(2)
    assert mug.mass == pytest.approx(cylinder.mass)
    # The body is 5 cm across the closing direction (y); the jaw opens 6.8 cm.
    assert mug.extents[1] == pytest.approx(cylinder.extents[1], abs=1e-3) == pytest.approx(0.05)
    assert mug.extents[0] > cylinder.extents[0] + 0.02  # the handle sticks out along +x


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"force_range": (5.0, 1.0)}, "expected 0 < LO <= HI"),
        ({"force_range": (0.0, 1.0)}, "expected 0 < LO <= HI"),
        ({"force_range": (1.0,)}, "expected two numbers"),
        ({"friction_rough": -1.0}, "friction_rough=-1.0"),
        ({"offset_range": float("nan")}, "offset_range=nan"),
        ({"mass": 0.0}, "mass=0.0"),
    ],
)
def test_invalid_space_is_refused(kwargs, message):
    with pytest.raises(ConfigError, match=message):
        SweepSpace(**kwargs)


def test_a_friction_beyond_any_real_surface_is_refused_naming_it():
    with pytest.raises(ConfigError, match=r"friction_smooth=50\.0; expected a sliding friction "
                                          r"coefficient from 0 to 10"):  # fmt: skip
        SweepSpace(friction_smooth=50.0)


def test_a_force_range_the_gripper_refuses_at_its_top_level_names_the_range():
    expected = (
        "force range 1 .. 1e+06 (grip_force at levels 1 and 10): parallel jaw grip_force="
        "1000000.0; expected a positive number up to 10000 N"
    )
    with pytest.raises(GripperError, match=re.escape(expected)):
        SweepSpace(force_range=(1.0, 1e6))


def test_a_gripper_without_the_force_parameter_names_its_numeric_ones():
    with pytest.raises(GripperError, match=r"no numeric parameter 'squeeze'.*joint_torque"):
        SweepSpace(gripper="soft_hand", force_param="squeeze", force_range=(0.1, 0.5))


def test_invalid_object_type_is_refused():
    with pytest.raises(ConfigError, match="object type 4"):
        sweep_object(4)


def test_invalid_shake_is_refused():
    with pytest.raises(ConfigError, match="cycles=-1"):
        Shake(cycles=-1)
    with pytest.raises(ConfigError, match="frequency=0"):
        Shake(frequency=0, cycles=1)


def test_sweep_shake_peak_acceleration():
    assert SWEEP_SHAKE.peak_acceleration == pytest.approx(0.01 * (6 * np.pi) ** 2)  # 3.55 m/s²


def test_shake_drops_a_weak_grip_that_a_plain_lift_keeps():
    # 4 N per pad on the smooth (0.3) 0.2 kg cylinder: 2.4 N of friction carries its 1.96 N
    # weight, not the 2.7 N it needs at the shake's 3.55 m/s² upwards.
    weak = dict(force_range=(4.0, 4.0))
    lifted = run_sample(SweepSpace(**weak, shake=Shake()).build_scene(CYLINDER_SMOOTH, 5), 0, 0, 0)
    assert lifted.outcome == "success"
    shaken = run_sample(SweepSpace(**weak).build_scene(CYLINDER_SMOOTH, 5), 0, 0, 0)
    assert shaken.outcome == "failure_dropped"
    assert shaken.reason.startswith("dropped while shaking")
    firm = run_sample(SweepSpace().build_scene(CYLINDER_SMOOTH, 10), 0, 0, 0)
    assert firm.outcome == "success"
    assert firm.steps > lifted.steps  # the shake was simulated


def test_an_object_wider_than_the_jaw_never_succeeds():
    wide = load_object("cylinder:0.04x0.08", mass=0.2)  # 8 cm across; the jaw opens 6.8 cm
    space = SweepSpace()
    s = sweep_samples(1, np.arange(24), space)
    outcomes = {
        run_sample(
            space.build_scene(int(s.object_type[i]), int(s.force[i]), obj=wide),
            s.offset_x_m[i],
            s.offset_y_m[i],
            s.angle[i],
        ).outcome
        for i in range(len(s))
    }
    assert "success" not in outcomes and "caged" not in outcomes


def test_without_friction_nothing_is_lifted():
    space = SweepSpace(friction_smooth=0.0, friction_rough=0.0)
    s = sweep_samples(2, np.arange(24), space)
    outcomes = [
        run_sample(
            space.build_scene(int(s.object_type[i]), 10),
            s.offset_x_m[i],
            s.offset_y_m[i],
            s.angle[i],
        ).outcome
        for i in range(len(s))
    ]
    assert "success" not in outcomes
    assert "failure_dropped" in outcomes  # they were gripped and slipped, not all collisions


def test_the_handle_is_in_the_way_when_the_gripper_comes_from_its_side():
    space = SweepSpace()
    mug = run_sample(space.build_scene(0, 10), 0.0, 0.0, 3.0)
    cylinder = run_sample(space.build_scene(2, 10), 0.0, 0.0, 3.0)
    assert mug.outcome == "object_collision"
    assert cylinder.outcome == "success"
    assert run_sample(space.build_scene(0, 10), 0.0, 0.0, 0.0).outcome == "success"


def test_object_types_agree_with_the_learning_side():
    fnn_data = pytest.importorskip("grasplens.learn.fnn_data")
    assert fnn_data.OBJECT_TYPES == OBJECT_TYPES

"""IK reaches what the arm can reach, says why not otherwise, and the best orientation is the one
of highest manipulability among the reachable ones."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose

from grasplens.geometry.se3 import SE3
from grasplens.planning.arm import build_arm
from grasplens.planning.ik import IKOptions, best_configuration, solve_ik
from grasplens.planning.kinematics import (
    PlanningError,
    manipulability,
    table_contacts,
    tcp_jacobian,
    tcp_pose,
)

DOWN = (0.0, 1.0, 0.0, 0.0)  # TCP z (approach) along world -z


@pytest.fixture(scope="module")
def arm():
    return build_arm()


def _angle(rot_a: np.ndarray, rot_b: np.ndarray) -> float:
    return float(np.arccos(np.clip((np.trace(rot_a.T @ rot_b) - 1) / 2, -1, 1)))


def _reachable_targets(arm, rng: np.random.Generator, n: int) -> list[SE3]:
    """TCP poses of random in-limit configurations that do not touch the table."""
    out = []
    while len(out) < n:
        q = rng.uniform(arm.q_min, arm.q_max)
        if not table_contacts(arm, q):
            out.append(tcp_pose(arm, q))
    return out


def test_random_reachable_targets_are_reached_within_1_mm_and_1_degree(arm) -> None:
    rng = np.random.default_rng(2024)
    for target in _reachable_targets(arm, rng, 12):
        result = solve_ik(arm, target, rng)
        assert result.success, result.reason
        assert result.reason == "reached" and result.contacts == ()
        assert np.all(result.q >= arm.q_min) and np.all(result.q <= arm.q_max)
        reached = tcp_pose(arm, result.q)
        assert np.linalg.norm(reached.translation - target.translation) < 1e-3
        assert np.rad2deg(_angle(reached.rotation, target.rotation)) < 1.0
        assert result.position_error < 1e-3 and result.orientation_error < np.deg2rad(1)
        assert result.position_error_mm == pytest.approx(1000 * result.position_error)
        assert 0 < result.iterations <= result.total_iterations
        assert table_contacts(arm, result.q) == ()


def test_the_same_generator_state_gives_the_same_solution(arm) -> None:
    target = _reachable_targets(arm, np.random.default_rng(5), 1)[0]
    a = solve_ik(arm, target, np.random.default_rng(11))
    b = solve_ik(arm, target, np.random.default_rng(11))
    assert_allclose(a.q, b.q, rtol=0, atol=0)
    assert a.total_iterations == b.total_iterations


def test_a_target_2_m_away_is_reported_unreachable_not_raised(arm) -> None:
    result = solve_ik(arm, SE3(pos=(1.45, 0.0, 0.3), quat=DOWN), np.random.default_rng(0))
    assert not result.success
    assert result.reason.startswith("unreachable") and "beyond the arm's reach" in result.reason
    assert result.iterations == 0 and result.attempts == 0


def test_a_target_within_reach_that_cannot_be_reached_says_it_did_not_converge(arm) -> None:
    # 1.1 m above the shoulder (within the reach bound), approaching downwards: the flange would
    # be 1.1 m + the hand's length above the shoulder, beyond the flange's reach, so no q exists
    above = arm.shoulder_world + [0.0, 0.0, 1.1]
    assert np.linalg.norm(above - arm.shoulder_world) < arm.reach
    target = SE3(pos=tuple(above), quat=DOWN)
    result = solve_ik(arm, target, np.random.default_rng(0), IKOptions(attempts=3))
    assert not result.success and result.reason.startswith("not converged in 3 attempts")
    assert result.position_error > 1e-3 and result.total_iterations > 0


def test_a_target_under_the_table_is_rejected_for_collision(arm) -> None:
    result = solve_ik(arm, SE3(pos=(0.0, 0.0, -0.1), quat=DOWN), np.random.default_rng(0))
    assert not result.success
    assert result.reason.startswith("collision: the hand touches the table") and result.contacts
    assert result.position_error < 1e-3  # it was reached, then rejected
    assert table_contacts(arm, result.q) == result.contacts
    # the hand's pose is the target's whatever the arm does: no other seed is tried
    assert result.attempts == 1


def test_a_pose_every_arm_configuration_reaches_through_the_table_is_rejected(arm) -> None:
    # Hand above the table, tilted so that the wrist must pass under the table top (found by
    # search; every seed tried reaches it with links 6-7 in the table).
    target = SE3(pos=(-0.231, -0.35, 0.18), quat=(0.8451, 0.448, 0.0548, 0.2865))
    options = IKOptions(attempts=6)
    result = solve_ik(arm, target, np.random.default_rng(0), options)
    assert not result.success and result.reason.startswith("collision: reached, but")
    assert result.contacts and all(name.startswith("panda_link") for name in result.contacts)
    assert result.attempts == options.attempts and result.position_error < 1e-3


def test_the_best_configuration_has_the_highest_manipulability_of_the_reachable(arm) -> None:
    point, normal = np.array([0.0, 0.0, 0.1]), np.array([0.0, 0.0, 1.0])
    choice = best_configuration(arm, point, normal, 8, np.random.default_rng(1))
    assert choice.chosen is not None and len(choice.results) == 8
    values = [manipulability(tcp_jacobian(arm, r.q)) if r.success else -1.0 for r in choice.results]
    assert choice.chosen.orientation == int(np.argmax(values))
    assert choice.chosen.manipulability == pytest.approx(max(values), rel=1e-12)
    pose = tcp_pose(arm, choice.chosen.joints)
    assert_allclose(pose.translation, point, atol=1e-3)
    assert_allclose(pose.rotation[:, 2], -normal, atol=np.deg2rad(1))
    assert choice.reachable == sum(v >= 0 for v in values)


def test_no_reachable_orientation_gives_none_with_one_reason_each(arm) -> None:
    choice = best_configuration(
        arm, np.array([1.5, 0.0, 0.2]), np.array([0.0, 0.0, 1.0]), 4, np.random.default_rng(0)
    )
    assert choice.chosen is None and choice.reachable == 0
    assert len(choice.reasons) == 4
    assert all(r.startswith(f"{k}: unreachable") for k, r in enumerate(choice.reasons))


def test_the_standoff_moves_the_tcp_out_along_the_normal(arm) -> None:
    point, normal = np.array([0.0, 0.0, 0.1]), np.array([0.0, 0.0, 2.0])
    choice = best_configuration(arm, point, normal, 2, np.random.default_rng(0), standoff=0.05)
    assert choice.chosen is not None
    assert_allclose(choice.chosen.pose_world_tcp.translation, [0, 0, 0.15], atol=1e-12)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"damping": 0.0}, "damping=0.0; expected a positive number"),
        ({"attempts": 2.5}, "attempts=2.5; expected an integer"),
        ({"max_iterations": True}, "max_iterations=True"),
        ({"null_gain": -1.0}, "null_gain=-1.0; expected a number >= 0"),
        ({"error_damping": float("nan")}, "error_damping=nan; expected a number >= 0"),
    ],
)
def test_bad_options_are_refused_by_name(kwargs, match) -> None:
    with pytest.raises(PlanningError, match=match):
        IKOptions(**kwargs)


def test_bad_inputs_are_refused_by_name(arm) -> None:
    rng = np.random.default_rng(0)
    with pytest.raises(PlanningError, match=r"q_init=.*expected \(7,\) finite"):
        solve_ik(arm, SE3(pos=(0, 0, 0.1), quat=DOWN), rng, q_init=np.zeros(6))
    with pytest.raises(PlanningError, match=r"point=.*expected \(3,\) finite"):
        best_configuration(arm, np.array([0.0, np.nan, 0]), np.array([0, 0, 1.0]), 2, rng)
    with pytest.raises(PlanningError, match="standoff=-0.1; expected metres >= 0"):
        best_configuration(arm, np.zeros(3), np.array([0, 0, 1.0]), 2, rng, standoff=-0.1)


def test_every_result_lies_within_the_joint_limits_even_from_a_seed_outside_them(arm) -> None:
    outside = np.zeros(7)  # joint 4's range is [-3.07, -0.07]: 0 is outside it
    assert outside[3] > arm.q_max[3]
    rng = np.random.default_rng(0)
    far = solve_ik(arm, SE3(pos=(1.45, 0.0, 0.3), quat=DOWN), rng, q_init=outside)
    near = solve_ik(arm, SE3(pos=(0.0, 0.0, 0.3), quat=DOWN), rng, q_init=outside)
    for result in (far, near):
        assert np.all(result.q >= arm.q_min) and np.all(result.q <= arm.q_max), result.reason

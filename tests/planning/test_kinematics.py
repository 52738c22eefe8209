"""Jacobians, Yoshikawa manipulability and the hand orientations about a normal."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose
from scipy.spatial.transform import Rotation

from grasplens.planning.arm import PANDA_Q_MAX, PANDA_Q_MIN, PANDA_READY, build_arm
from grasplens.planning.kinematics import (
    PlanningError,
    manipulability,
    orientations,
    tcp_jacobian,
    tcp_pose,
)


@pytest.fixture(scope="module")
def arm():
    return build_arm()


def _finite_difference_jacobian(arm, q: np.ndarray, h: float = 1e-6) -> np.ndarray:
    """(6, 7): central differences of the TCP position and of its rotation (rotation vector of
    R(q + h) R(q - h)ᵀ, world frame)."""
    jac = np.zeros((6, 7))
    for i in range(7):
        step = np.zeros(7)
        step[i] = h
        plus, minus = tcp_pose(arm, q + step), tcp_pose(arm, q - step)
        jac[:3, i] = (plus.translation - minus.translation) / (2 * h)
        turn = Rotation.from_matrix(plus.rotation @ minus.rotation.T).as_rotvec()
        jac[3:, i] = turn / (2 * h)
    return jac


def test_the_mujoco_jacobian_is_the_derivative_of_the_forward_kinematics(arm) -> None:
    rng = np.random.default_rng(7)
    for q in [PANDA_READY, *rng.uniform(PANDA_Q_MIN + 1e-3, PANDA_Q_MAX - 1e-3, (4, 7))]:
        assert_allclose(tcp_jacobian(arm, q), _finite_difference_jacobian(arm, q), atol=1e-7)


def test_manipulability_is_the_product_of_the_singular_values(arm) -> None:
    rng = np.random.default_rng(8)
    for q in [PANDA_READY, *rng.uniform(PANDA_Q_MIN, PANDA_Q_MAX, (4, 7))]:
        jac = tcp_jacobian(arm, q)
        assert manipulability(jac) > 0
        assert_allclose(manipulability(jac), np.prod(np.linalg.svd(jac[:3])[1]), rtol=1e-9)
        assert_allclose(manipulability(jac, "full"), np.prod(np.linalg.svd(jac)[1]), rtol=1e-9)
        assert manipulability(jac[:3]) == manipulability(jac)


def test_the_default_uses_the_translational_rows_only() -> None:
    jac = np.random.default_rng(9).normal(size=(6, 7))
    changed = jac.copy()
    changed[3:] *= 10.0
    assert manipulability(changed) == manipulability(jac)
    assert manipulability(changed, "full") > manipulability(jac, "full")


@given(st.integers(0, 2**32 - 1))
@settings(max_examples=30, deadline=None)
def test_manipulability_is_invariant_under_a_rotation_of_the_frame(seed: int) -> None:
    rng = np.random.default_rng(seed)
    jac = rng.normal(size=(3, 7))
    rot = Rotation.random(random_state=seed).as_matrix()
    assert_allclose(manipulability(rot @ jac), manipulability(jac), rtol=1e-9)


def test_a_rank_deficient_jacobian_has_zero_manipulability() -> None:
    jac = np.zeros((3, 7))
    jac[0, 0] = jac[1, 1] = 1.0  # no motion along z
    assert manipulability(jac) == 0.0


@pytest.mark.parametrize(
    ("jac", "part", "match"),
    [
        (np.zeros((4, 7)), "translation", r"\(3, n\) or \(6, n\).*\(4, 7\)"),
        (np.zeros(7), "translation", r"got shape \(7,\)"),
        (np.zeros((6, 7)), "rotation", "part='rotation'; expected one of 'translation', 'full'"),
        (np.zeros((3, 7)), "full", r"part='full' needs a \(6, n\)"),
        (np.full((6, 7), np.nan), "translation", "non-finite"),
    ],
)
def test_manipulability_refuses_bad_input_naming_it(jac, part, match) -> None:
    with pytest.raises(PlanningError, match=match):
        manipulability(jac, part)


@given(
    st.lists(st.floats(-1, 1), min_size=3, max_size=3).filter(lambda v: np.linalg.norm(v) > 1e-3),
    st.integers(1, 12),
)
@settings(max_examples=60, deadline=None)
def test_orientations_point_the_palm_into_the_surface_at_even_turns(normal, m) -> None:
    rots = orientations(np.array(normal), m)
    unit = np.array(normal) / np.linalg.norm(normal)
    assert rots.shape == (m, 3, 3)
    for rot in rots:
        assert_allclose(rot.T @ rot, np.eye(3), atol=1e-12)
        assert_allclose(np.linalg.det(rot), 1.0, atol=1e-12)
        assert_allclose(rot[:, 2], -unit, atol=1e-12)
    for k in range(m):
        cos = np.clip(rots[0][:, 0] @ rots[k][:, 0], -1, 1)
        sin = np.cross(rots[0][:, 0], rots[k][:, 0]) @ rots[0][:, 2]
        assert_allclose(np.arctan2(sin, cos) % (2 * np.pi), 2 * np.pi * k / m, atol=1e-9)


def test_orientations_of_a_normal_along_x_use_the_y_reference() -> None:
    rots = orientations(np.array([2.0, 0, 0]), 4)
    assert_allclose(rots[0][:, 2], [-1, 0, 0])
    assert_allclose(rots[0][:, 0], [0, 1, 0], atol=1e-12)


@pytest.mark.parametrize(
    ("normal", "m", "match"),
    [
        (np.zeros(3), 4, "normal=.*non-zero"),
        (np.array([0, 0, np.inf]), 4, "finite"),
        (np.ones(2), 4, r"\(3,\) vector"),
        (np.array([0, 0, 1.0]), 0, "m=0; expected an integer >= 1"),
        (np.array([0, 0, 1.0]), 2.5, "m=2.5"),
        (np.array([0, 0, 1.0]), True, "m=True"),
    ],
)
def test_orientations_refuse_bad_input_naming_it(normal, m, match) -> None:
    with pytest.raises(PlanningError, match=match):
        orientations(normal, m)

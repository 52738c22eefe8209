"""SE3 poses and quaternions: the conventions the sampler, the scenes and the database rely on."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose

from grasplens.errors import GeometryError
from grasplens.geometry.se3 import (
    SE3,
    matrix_to_quat,
    quat_canonical,
    quat_multiply,
    quat_to_matrix,
    quaternions_from_uniforms,
    random_quaternion,
)

unit = st.floats(0.0, 1.0, exclude_max=True, allow_nan=False)
uniforms = st.tuples(unit, unit, unit).map(np.array)
quats = uniforms.map(quaternions_from_uniforms)
coord = st.floats(-10.0, 10.0, allow_nan=False)
positions = st.tuples(coord, coord, coord)
poses = st.builds(lambda p, q: SE3(p, tuple(q)), positions, quats)


def same_rotation(q1: np.ndarray, q2: np.ndarray, atol: float = 1e-9) -> bool:
    """q and -q are the same rotation."""
    return bool(np.allclose(q1, q2, atol=atol) or np.allclose(q1, -q2, atol=atol))


@settings(max_examples=200, deadline=None)
@given(quats)
def test_matrix_of_a_quaternion_is_a_rotation(q):
    rot = quat_to_matrix(q)
    assert_allclose(rot @ rot.T, np.eye(3), atol=1e-12)
    assert_allclose(np.linalg.det(rot), 1.0, atol=1e-12)


@settings(max_examples=200, deadline=None)
@given(quats)
def test_quaternion_matrix_round_trip(q):
    back = matrix_to_quat(quat_to_matrix(q))
    assert back[0] >= 0.0
    assert_allclose(np.linalg.norm(back), 1.0, atol=1e-12)
    assert same_rotation(back, q, atol=1e-9)
    assert_allclose(quat_to_matrix(back), quat_to_matrix(q), atol=1e-12)


@settings(max_examples=100, deadline=None)
@given(st.lists(st.floats(-5.0, 5.0, allow_nan=False), min_size=4, max_size=4))
def test_canonical_form_is_unit_with_non_negative_w(raw):
    raw = np.array(raw)
    if np.linalg.norm(raw) < 1e-3:
        return
    q = quat_canonical(raw)
    assert q[0] >= 0.0
    assert_allclose(np.linalg.norm(q), 1.0, atol=1e-12)
    assert_allclose(quat_to_matrix(q), quat_to_matrix(raw / np.linalg.norm(raw)), atol=1e-12)


@settings(max_examples=100, deadline=None)
@given(positions, quats, st.floats(0.1, 10.0))
def test_sign_flipped_and_scaled_quaternions_give_equal_poses(pos, q, scale):
    a = SE3(pos, tuple(q))
    b = SE3(pos, tuple(-q))
    assert a == b
    assert a.quat[0] >= 0.0
    assert_allclose(SE3(pos, tuple(scale * q)).quat, a.quat, atol=1e-12)


@pytest.mark.parametrize(
    "quat",
    [(0.0, 1.0, 0.0, 0.0), (0.0, 0.0, 1.0, 0.0), (0.0, 0.0, 0.6, 0.8), (1e-17, 1.0, 0.0, 0.0)],
)
def test_half_turns_and_their_negation_compare_equal(quat):
    # w == 0 (or within rounding of it): the sign of w alone cannot pick between q and -q.
    assert SE3(quat=quat) == SE3(quat=tuple(-np.array(quat)))


def test_half_turn_from_a_matrix_equals_the_same_half_turn_from_a_quaternion():
    half_turn_x = np.diag([1.0, -1.0, -1.0, 1.0])
    assert SE3.from_matrix(half_turn_x) == SE3(quat=(0.0, -1.0, 0.0, 0.0))


def test_default_pose_is_identity():
    assert_allclose(SE3().as_matrix(), np.eye(4), atol=0)
    points = np.array([[0.1, -0.2, 0.3], [1.0, 2.0, 3.0]])
    assert_allclose(SE3().apply(points), points, atol=0)


@settings(max_examples=100, deadline=None)
@given(poses)
def test_inverse_composes_to_identity(pose):
    assert_allclose((pose @ pose.inverse()).as_matrix(), np.eye(4), atol=1e-9)
    assert_allclose((pose.inverse() @ pose).as_matrix(), np.eye(4), atol=1e-9)
    assert_allclose(pose.inverse().as_matrix(), np.linalg.inv(pose.as_matrix()), atol=1e-9)


@settings(max_examples=100, deadline=None)
@given(poses, poses, positions)
def test_composition_applies_right_then_left(a, b, point):
    p = np.array(point)
    assert_allclose((a @ b).apply(p), a.apply(b.apply(p)), atol=1e-9)
    assert_allclose((a @ b).as_matrix(), a.as_matrix() @ b.as_matrix(), atol=1e-9)


@settings(max_examples=100, deadline=None)
@given(poses, st.lists(positions, min_size=1, max_size=5))
def test_apply_agrees_with_homogeneous_matrix(pose, points):
    p = np.array(points)
    homogeneous = np.c_[p, np.ones(len(p))] @ pose.as_matrix().T
    assert_allclose(pose.apply(p), homogeneous[:, :3], atol=1e-9)
    assert_allclose(pose.apply(p[0]), homogeneous[0, :3], atol=1e-9)


@settings(max_examples=100, deadline=None)
@given(poses)
def test_from_matrix_round_trip(pose):
    back = SE3.from_matrix(pose.as_matrix())
    assert_allclose(back.pos, pose.pos, atol=1e-12)
    assert_allclose(back.rotation, pose.rotation, atol=1e-9)


@settings(max_examples=200, deadline=None)
@given(quats, quats)
def test_quat_multiply_is_the_product_of_rotations(q1, q2):
    product = quat_multiply(q1, q2)
    assert_allclose(np.linalg.norm(product), 1.0, atol=1e-12)
    assert_allclose(quat_to_matrix(product), quat_to_matrix(q1) @ quat_to_matrix(q2), atol=1e-12)


def test_quat_multiply_broadcasts():
    rng = np.random.default_rng(3)
    q1, q2 = random_quaternion(rng, 5), random_quaternion(rng, 1)
    product = quat_multiply(q1, q2)
    assert product.shape == (5, 4)
    assert_allclose(quat_to_matrix(product), quat_to_matrix(q1) @ quat_to_matrix(q2)[0], atol=1e-12)


def test_random_quaternion_shapes_and_unit_norm():
    rng = np.random.default_rng(0)
    single = random_quaternion(rng)
    assert single.shape == (4,)
    batch = random_quaternion(rng, 1000)
    assert batch.shape == (1000, 4)
    assert_allclose(np.linalg.norm(batch, axis=1), 1.0, atol=1e-12)
    assert np.all(batch[:, 0] >= 0.0)


def test_random_quaternion_is_reproducible_from_the_generator_seed():
    a = random_quaternion(np.random.default_rng(42), 10)
    b = random_quaternion(np.random.default_rng(42), 10)
    assert_allclose(a, b, atol=0)
    assert not np.allclose(a, random_quaternion(np.random.default_rng(43), 10))


@pytest.fixture(scope="module")
def uniform_rotations() -> np.ndarray:
    return quat_to_matrix(random_quaternion(np.random.default_rng(12345), 20000))


def test_random_rotations_have_zero_mean_matrix(uniform_rotations):
    # Uniform (Haar) measure on SO(3): E[R] = 0; any bias towards the identity or an axis shows.
    assert_allclose(uniform_rotations.mean(axis=0), np.zeros((3, 3)), atol=0.03)


def test_random_rotation_angles_follow_the_haar_distribution(uniform_rotations):
    cos_angle = np.clip((np.trace(uniform_rotations, axis1=1, axis2=2) - 1) / 2, -1.0, 1.0)
    angles = np.sort(np.arccos(cos_angle))
    empirical = np.arange(1, len(angles) + 1) / len(angles)
    expected = (angles - np.sin(angles)) / np.pi
    # Kolmogorov-Smirnov distance; the 99.9% critical value for n = 20000 is about 0.014.
    assert np.max(np.abs(empirical - expected)) < 0.015


@pytest.mark.parametrize(
    ("pos", "quat", "shown"),
    [
        ((0.0, 0.0), (1.0, 0.0, 0.0, 0.0), "(2,)"),
        ((0.0, 0.0, 0.0, 0.0), (1.0, 0.0, 0.0, 0.0), "(4,)"),
        ((0.0, 0.0, 0.0), (1.0, 0.0, 0.0), "(3,)"),
        ((0.0, 0.0, 0.0), (1.0, 0.0, 0.0, 0.0, 0.0), "(5,)"),
    ],
)
def test_wrong_shapes_are_refused_naming_the_shape(pos, quat, shown):
    with pytest.raises(GeometryError, match="SE3 needs pos \\(3,\\) and quat \\(4,\\)") as info:
        SE3(pos, quat)
    assert shown in str(info.value)


@pytest.mark.parametrize(
    ("pos", "quat", "shown"),
    [
        ((0.0, np.nan, 0.0), (1.0, 0.0, 0.0, 0.0), "nan"),
        ((0.0, 0.0, 0.0), (1.0, np.inf, 0.0, 0.0), "inf"),
        ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 0.0), "[0. 0. 0. 0.]"),
    ],
)
def test_non_finite_values_and_zero_quaternion_are_refused(pos, quat, shown):
    with pytest.raises(GeometryError, match="finite values and a non-zero quaternion") as info:
        SE3(pos, quat)
    assert shown in str(info.value)


def test_from_matrix_needs_a_4x4_matrix():
    with pytest.raises(GeometryError, match=r"needs a \(4, 4\) matrix, got shape \(3, 3\)"):
        SE3.from_matrix(np.eye(3))

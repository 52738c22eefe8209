"""The grip rule: how hard fingers squeeze an object against each other, and what a grip needs."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from grasplens.geometry.se3 import quat_to_matrix
from grasplens.sim.grip import MIN_SQUEEZE, STANDARD_GRAVITY, grip_squeeze, is_grip, squeeze

X = np.array([1.0, 0.0, 0.0])


def test_two_fingers_pressing_against_each_other_squeeze_with_their_force():
    normals = np.array([X, -X])
    assert squeeze(normals, [80.0, 80.0], [0, 1]) == pytest.approx(80.0)
    # Unequal pushes (the object accelerates): only the part that cancels squeezes.
    assert squeeze(normals, [80.0, 30.0], [0, 1]) == pytest.approx(30.0)


def test_three_fingers_at_120_degrees_squeeze_with_one_and_a_half_times_their_force():
    angles = 2 * np.pi * np.arange(3) / 3
    inward = -np.column_stack([np.cos(angles), np.sin(angles), np.zeros(3)])
    assert squeeze(inward, [2.0, 2.0, 2.0], [0, 1, 2]) == pytest.approx(3.0)


def test_a_hook_or_a_wedged_finger_does_not_squeeze():
    # One finger carrying the weight (a hook), however many contacts it has.
    assert squeeze([[0, 0, 1.0], [0, 0.1, 0.995]], [3.0, 2.0], [1, 1]) == 0.0
    # One finger wedged in a gap presses both sides: its own pushes cancel, no squeeze.
    assert squeeze(np.array([X, -X]), [5.0, 5.0], [2, 2]) == 0.0
    # Two fingers pushing the same way (the table answers): no squeeze.
    assert squeeze(np.array([X, X]), [5.0, 5.0], [0, 1]) == pytest.approx(0.0, abs=1e-12)
    assert squeeze(np.zeros((0, 3)), [], []) == 0.0


@settings(max_examples=50, deadline=None)
@given(
    forces=st.lists(st.floats(0.0, 100.0), min_size=1, max_size=8),
    seed=st.integers(0, 2**32 - 1),
)
def test_squeeze_is_frame_free_and_at_most_half_the_total_force(forces, seed):
    rng = np.random.default_rng(seed)
    n = len(forces)
    normals = rng.normal(size=(n, 3))
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    fingers = rng.integers(0, 3, size=n)
    s = squeeze(normals, forces, fingers)
    assert 0.0 <= s <= sum(forces) / 2 + 1e-9
    q = rng.normal(size=4)
    rotation = quat_to_matrix(q / np.linalg.norm(q))
    np.testing.assert_allclose(squeeze(normals @ rotation.T, forces, fingers), s, atol=1e-9)


def test_a_grip_must_be_able_to_carry_the_weight_by_friction():
    assert grip_squeeze(0.01, 0.8) == MIN_SQUEEZE  # light: the floor
    # 0.75 kg at friction 0.8: two opposing contacts carry m g with 2 mu S.
    assert grip_squeeze(0.75, 0.8) == pytest.approx(0.75 * STANDARD_GRAVITY / 1.6)
    assert grip_squeeze(0.1, 0.0) == math.inf  # without friction nothing is gripped
    normals = np.array([X, -X])
    assert is_grip(normals, [3.0, 3.0], [0, 1], mass=0.4, friction=0.8)
    assert not is_grip(normals, [3.0, 3.0], [0, 1], mass=1.0, friction=0.8)
    assert not is_grip(normals, [0.4, 0.4], [0, 1], mass=0.01, friction=0.8)

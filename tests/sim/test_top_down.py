"""TopDownSampler: vertical approach over the footprint, reproducible per (seed, id)."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose

from grasplens.errors import ConfigError
from grasplens.geometry.se3 import SE3, quat_to_matrix
from grasplens.objects import load_object, stable_poses
from grasplens.sim.sampler import hypothesis_uniforms
from grasplens.sim.top_down import STREAM_TOP_DOWN, TopDownSampler


@pytest.fixture(scope="module")
def star():
    obj = load_object("star")
    return obj, stable_poses(obj)[0].transform


def _world(pose: SE3, h):
    pos = h.pos @ pose.rotation.T + pose.translation
    rot = pose.rotation @ quat_to_matrix(h.quat)
    return pos, rot


def test_poses_approach_straight_down_within_the_offset_box(star):
    obj, pose = star
    h = TopDownSampler(pose_world_obj=pose).sample(obj.mesh, 7, np.arange(300))
    pos, rot = _world(pose, h)
    assert_allclose(rot[:, :, 2], np.tile([0.0, 0.0, -1.0], (300, 1)), atol=1e-12)
    centre = pose.rotation @ obj.mesh.center_mass + pose.translation
    shift = pos[:, :2] - centre[:2]
    assert np.all(np.abs(shift) <= 0.03 + 1e-12)
    assert np.abs(shift).max() > 0.025  # the whole box is used
    assert_allclose(pos[:, 2], 0.3 * 0.012, atol=1e-9)  # 30 % of the plate's thickness
    yaw = np.arctan2(rot[:, 1, 0], rot[:, 0, 0]) % (2 * np.pi)
    assert np.histogram(yaw, bins=4, range=(0, 2 * np.pi))[0].min() > 40  # yaw spread evenly
    assert_allclose(h.offset, 0.0)


def test_surface_point_is_on_the_top_face_below_the_tcp(star):
    obj, pose = star
    h = TopDownSampler((0.0, 0.0), pose_world_obj=pose).sample(obj.mesh, 0, np.arange(5))
    surface = h.surface @ pose.rotation.T + pose.translation
    pos, _ = _world(pose, h)
    assert_allclose(surface[:, :2], pos[:, :2], atol=1e-9)
    assert_allclose(surface[:, 2], 0.012, atol=1e-9)


def test_surface_beside_the_object_is_the_nearest_surface_point():
    obj = load_object("triangle")
    pose = stable_poses(obj)[0].transform
    # The right angle is at the bounding box's (-x, -y) corner: its opposite corner is empty.
    far = (0.045, 0.045)
    sampler = TopDownSampler(far, pose_world_obj=pose)
    h = sampler.sample(obj.mesh, 0, [0])
    distance = obj.mesh.nearest.on_surface(h.pos)[1]
    assert_allclose(np.linalg.norm(h.surface - h.pos, axis=1), distance, atol=1e-9)


def test_same_seed_and_id_give_the_same_pose_in_any_batch(star):
    obj, pose = star
    sampler = TopDownSampler(pose_world_obj=pose)
    whole = sampler.sample(obj.mesh, 3, np.arange(20))
    part = sampler.sample(obj.mesh, 3, np.array([17, 4]))
    assert_allclose(part.pos, whole.pos[[17, 4]])
    assert_allclose(part.quat, whole.quat[[17, 4]])
    other = sampler.sample(obj.mesh, 4, np.arange(20))
    assert not np.allclose(other.pos, whole.pos)


def test_draws_come_from_the_top_down_stream(star):
    obj, _ = star
    h = TopDownSampler((0.0, 1.0), (0.0, 1.0), pose_world_obj=SE3()).sample(obj.mesh, 5, [9, 2])
    u = hypothesis_uniforms(5, np.array([9, 2]), 3, STREAM_TOP_DOWN)
    assert STREAM_TOP_DOWN == 2  # 0 and 1 belong to the surface and neighbourhood samplers
    assert_allclose(h.pos[:, :2], obj.mesh.center_mass[:2] + u[:, :2], atol=1e-12)


@pytest.mark.parametrize(
    ("kwargs", "expected"),
    [
        ({"offset_range": (0.03, -0.03)}, "offset_range"),
        ({"yaw_range": (0.0, np.inf)}, "yaw_range"),
        ({"height_fraction": 1.5}, "height_fraction=1.5"),
    ],
)
def test_bad_settings_are_refused_by_name(kwargs, expected):
    with pytest.raises(ConfigError, match=expected):
        TopDownSampler(**kwargs)

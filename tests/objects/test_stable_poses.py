"""Stable resting poses: ranking, contact with the plane, determinism, caching."""

from __future__ import annotations

import importlib
import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose

from grasplens.errors import ConfigError
from grasplens.objects import load_object, stable_poses

# The package re-exports the function under the module's name; fetch the module itself.
stable_poses_module = importlib.import_module("grasplens.objects.stable_poses")


@pytest.fixture(scope="module")
def box():
    return load_object("box:0.12x0.08x0.04")


def _resting_vertices(obj, pose):
    return pose.transform.apply(obj.mesh.vertices)


def test_a_box_most_likely_lies_on_its_largest_face(box):
    best = stable_poses(box)[0]
    resting = _resting_vertices(box, best)
    assert_allclose(resting[:, 2].max() - resting[:, 2].min(), 0.04, atol=1e-9)


def test_every_pose_touches_the_plane_with_the_com_above_the_origin(box):
    for pose in stable_poses(box):
        assert_allclose(_resting_vertices(box, pose)[:, 2].min(), 0.0, atol=1e-12)
        assert_allclose(pose.transform.apply(box.com)[:2], 0.0, atol=1e-12)


def test_poses_are_ranked_by_probability(box):
    poses = stable_poses(box)
    probabilities = [p.probability for p in poses]
    assert [p.index for p in poses] == list(range(len(poses)))
    assert probabilities == sorted(probabilities, reverse=True)
    assert 0.0 < sum(probabilities) <= 1.0 + 1e-9
    assert len(stable_poses(box, max_poses=2)) == 2


def test_same_result_on_every_call_and_cached(box):
    first = stable_poses(box)
    assert stable_poses(box) is first or stable_poses(box) == first
    stable_poses_module._compute.cache_clear()
    again = stable_poses(load_object("box:0.12x0.08x0.04"))
    assert again == first  # recomputed from scratch, identical
    hits = stable_poses_module._compute.cache_info().hits
    stable_poses(box)
    assert stable_poses_module._compute.cache_info().hits == hits + 1


def test_mug_stands_upright_in_one_of_its_poses():
    mug = load_object("mug")
    up = [p.transform.rotation[:, 2] @ [0, 0, 1] for p in stable_poses(mug)]
    assert max(up) > 0.999


def test_bad_max_poses_is_refused(box):
    with pytest.raises(ConfigError, match=r"max_poses 0 is invalid; expected an integer >= 1"):
        stable_poses(box, max_poses=0)


@settings(max_examples=15, deadline=None)
@given(st.tuples(*[st.floats(0.02, 0.3)] * 3).filter(lambda e: sorted(e)[1] - sorted(e)[0] > 0.005))
def test_boxes_rest_lowest_on_their_largest_face(extents):
    obj = load_object("box:" + "x".join(f"{e:.4f}" for e in extents))
    resting = _resting_vertices(obj, stable_poses(obj)[0])
    assert_allclose(np.ptp(resting[:, 2]), min(obj.extents), atol=1e-9)
    assert_allclose(resting[:, 2].min(), 0.0, atol=1e-12)


def _matrices(poses):
    return [(p.transform.pos, p.transform.quat, p.probability) for p in poses]


def test_poses_are_kept_on_disk_and_read_back_bit_for_bit(box, tmp_path, monkeypatch):
    monkeypatch.setenv("GRASPLENS_CACHE_DIR", str(tmp_path))
    stable_poses_module._compute.cache_clear()
    computed = stable_poses(box)
    assert len(list(tmp_path.glob("stable-poses-*.json"))) == 1
    stable_poses_module._compute.cache_clear()

    def no_computing(key):
        raise AssertionError("recomputed although cached on disk")

    monkeypatch.setattr(stable_poses_module, "_from_trimesh", no_computing)
    assert _matrices(stable_poses(box)) == _matrices(computed)
    stable_poses_module._compute.cache_clear()


def test_a_damaged_cache_file_is_recomputed_and_replaced(box, tmp_path, monkeypatch):
    monkeypatch.setenv("GRASPLENS_CACHE_DIR", str(tmp_path))
    stable_poses_module._compute.cache_clear()
    computed = stable_poses(box)
    (file,) = tmp_path.glob("stable-poses-*.json")
    file.write_text('[{"matrix": [1, 2')  # cut off mid-write
    stable_poses_module._compute.cache_clear()
    assert _matrices(stable_poses(box)) == _matrices(computed)
    assert json.loads(file.read_text())[0]["probability"] == computed[0].probability
    stable_poses_module._compute.cache_clear()


def test_an_unwritable_cache_folder_only_costs_the_computation(box, tmp_path, monkeypatch):
    blocker = tmp_path / "a-file"
    blocker.write_text("not a folder")
    monkeypatch.setenv("GRASPLENS_CACHE_DIR", str(blocker / "cache"))
    stable_poses_module._compute.cache_clear()
    assert len(stable_poses(box)) >= 2
    stable_poses_module._compute.cache_clear()

"""Depth images to clouds: exact back-projection, skipped pixels, the PNG and intrinsics files."""

from __future__ import annotations

import json

import cv2
import numpy as np
import pytest

from grasplens.geometry.se3 import SE3
from grasplens.perception import PerceptionError
from grasplens.perception.depth import (
    Intrinsics,
    depth_to_cloud,
    read_depth_png,
    read_intrinsics,
    write_depth_png,
)

K = Intrinsics(fx=120.0, fy=110.0, cx=31.5, cy=22.0, width=64, height=48)


def _project(points: np.ndarray, k: Intrinsics) -> np.ndarray:
    """(n, 2) pixel (u, v) of camera-frame points (n, 3)."""
    return np.column_stack(
        [k.fx * points[:, 0] / points[:, 2] + k.cx, k.fy * points[:, 1] / points[:, 2] + k.cy]
    )


def test_each_pixel_becomes_the_point_that_projects_back_onto_it():
    rng = np.random.default_rng(0)
    depth = rng.uniform(0.3, 2.0, (48, 64)).astype(np.float32)
    cloud = depth_to_cloud(depth, K)
    assert cloud.shape == (48 * 64, 3)
    v, u = np.mgrid[0:48, 0:64]
    np.testing.assert_allclose(
        _project(cloud, K), np.column_stack([u.ravel(), v.ravel()]), atol=1e-9
    )
    np.testing.assert_allclose(cloud[:, 2], depth.ravel(), rtol=1e-7)


def test_zero_nan_inf_and_far_pixels_are_skipped():
    depth = np.full((48, 64), 1.0)
    depth[0, 0], depth[1, 1], depth[2, 2], depth[3, 3], depth[4, 4] = 0, np.nan, np.inf, -1, 5.0
    assert len(depth_to_cloud(depth, K)) == 48 * 64 - 4
    assert len(depth_to_cloud(depth, K, max_depth=2.0)) == 48 * 64 - 5
    assert depth_to_cloud(np.zeros((48, 64)), K).shape == (0, 3)


def test_the_world_frame_cloud_is_the_camera_cloud_moved_by_the_pose():
    depth = np.random.default_rng(1).uniform(0.5, 1.0, (48, 64))
    pose = SE3(pos=(0.3, -0.2, 0.5), quat=(0.9, 0.1, -0.3, 0.2))
    np.testing.assert_allclose(
        depth_to_cloud(depth, K, pose_world_cam=pose), pose.apply(depth_to_cloud(depth, K))
    )


def test_a_depth_png_in_millimetres_round_trips_to_the_millimetre(tmp_path):
    depth = np.random.default_rng(2).uniform(0.2, 3.0, (48, 64)).astype(np.float32)
    depth[5, 5] = 0.0
    depth[6, 6] = np.nan
    path = tmp_path / "depth.png"
    write_depth_png(path, depth)
    raw = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
    assert raw.dtype == np.uint16 and raw[10, 10] == round(float(depth[10, 10]) * 1000)
    back = read_depth_png(path)
    assert back.dtype == np.float32 and back[5, 5] == 0 and back[6, 6] == 0
    valid = np.isfinite(depth) & (depth > 0)
    np.testing.assert_allclose(back[valid], depth[valid], atol=0.5e-3 + 1e-6)


def test_a_depth_too_far_for_16_bits_is_refused(tmp_path):
    with pytest.raises(PerceptionError, match="does not fit a 16-bit PNG"):
        write_depth_png(tmp_path / "d.png", np.full((4, 4), 70.0))


def test_depth_png_errors_name_the_file(tmp_path):
    with pytest.raises(PerceptionError, match="missing.png' does not exist"):
        read_depth_png(tmp_path / "missing.png")
    eight = tmp_path / "eight.png"
    cv2.imwrite(str(eight), np.zeros((4, 4), np.uint8))
    with pytest.raises(PerceptionError, match="eight.png' is uint8 with 1 channel"):
        read_depth_png(eight)
    junk = tmp_path / "junk.png"
    junk.write_text("not an image")
    with pytest.raises(PerceptionError, match="junk.png' cannot be read as an image"):
        read_depth_png(junk)


def test_depth_image_shape_errors():
    with pytest.raises(PerceptionError, match=r"shape \(48,\); expected \(height, width\)"):
        depth_to_cloud(np.ones(48), K)
    with pytest.raises(
        PerceptionError, match="is 32 x 48 pixels but the intrinsics are for 64 x 48"
    ):
        depth_to_cloud(np.ones((48, 32)), K)


def test_intrinsics_are_read_from_json(tmp_path):
    path = tmp_path / "k.json"
    path.write_text(json.dumps({"fx": 525, "fy": 525.0, "cx": 319.5, "cy": 239.5, "width": 640}))
    k = read_intrinsics(path)
    assert k == Intrinsics(525, 525.0, 319.5, 239.5, width=640)
    np.testing.assert_array_equal(k.matrix, [[525, 0, 319.5], [0, 525, 239.5], [0, 0, 1]])


@pytest.mark.parametrize(
    ("content", "match"),
    [
        ("{", "is not readable JSON"),
        ("[1, 2]", "holds a list; expected an object"),
        ('{"fx": 1, "fy": 1, "cx": 0}', "lacks cy"),
        ('{"fx": 1, "fy": 1, "cx": 0, "cy": 0, "f": 2}', "unknown keys f"),
        ('{"fx": -5, "fy": 1, "cx": 0, "cy": 0}', "fx=-5; expected a positive focal length"),
        ('{"fx": 5, "fy": 0, "cx": 0, "cy": 0}', "fy=0; expected a positive focal length"),
        ('{"fx": 5, "fy": 5, "cx": "a", "cy": 0}', "cx='a'; expected a finite number"),
        ('{"fx": 5, "fy": 5, "cx": 0, "cy": 0, "width": 0}', "width=0; expected a positive"),
    ],
)
def test_bad_intrinsics_files_are_refused_naming_file_and_value(tmp_path, content, match):
    path = tmp_path / "bad.json"
    path.write_text(content)
    with pytest.raises(PerceptionError, match="bad.json") as info:
        read_intrinsics(path)
    assert info.match(match)


def test_a_missing_intrinsics_file_is_named(tmp_path):
    with pytest.raises(PerceptionError, match="nope.json' does not exist; expected JSON with fx"):
        read_intrinsics(tmp_path / "nope.json")


@pytest.mark.parametrize("scale", [0.0, -0.001, float("nan")])
def test_a_non_positive_png_scale_is_refused(tmp_path, scale):
    # before: scale 0 divided by zero, a negative one wrote an all-zero image without a word
    with pytest.raises(PerceptionError, match=r"depth PNG scale=.*expected a positive number"):
        write_depth_png(tmp_path / "d.png", np.ones((4, 4)), scale=scale)
    write_depth_png(tmp_path / "ok.png", np.ones((4, 4)))
    with pytest.raises(PerceptionError, match=r"depth PNG scale=.*expected a positive number"):
        read_depth_png(tmp_path / "ok.png", scale=scale)


def test_writing_a_depth_png_where_it_cannot_go_names_the_path(tmp_path):
    with pytest.raises(PerceptionError, match=r"nope/d.png' cannot be written"):
        write_depth_png(tmp_path / "nope" / "d.png", np.ones((4, 4)))
    with pytest.raises(PerceptionError, match=r"shape \(0, 4\) has no pixels"):
        write_depth_png(tmp_path / "e.png", np.ones((0, 4)))


def test_bad_depth_values_and_max_depth_are_refused():
    with pytest.raises(PerceptionError, match="depth image cannot be read as numbers"):
        depth_to_cloud([["a", "b"]], K)
    for bad in (0.0, -1.0, float("nan")):
        # before: an empty cloud, as if the camera had seen nothing
        with pytest.raises(PerceptionError, match=r"max_depth=.*expected a positive number \(m\)"):
            depth_to_cloud(np.ones((48, 64)), K, max_depth=bad)

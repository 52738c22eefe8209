"""Stereo: SGBM disparities of a known shift, depth = fx·B/d, agreement with rendered depth."""

from __future__ import annotations

import json
import os

os.environ.setdefault("MUJOCO_GL", "egl")  # effective only if mujoco is not imported yet

import cv2  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from grasplens.perception import PerceptionError  # noqa: E402
from grasplens.perception.stereo import (  # noqa: E402
    SGBMParams,
    StereoCalibration,
    disparity_sgbm,
    disparity_to_depth,
    read_stereo_calibration,
    read_stereo_pair,
    stereo_to_cloud,
)


def _shifted_pair(shift: int, shape=(96, 160)) -> tuple[np.ndarray, np.ndarray]:
    """A random-block texture and the same seen ``shift`` px to the left (a fronto-parallel
    plane at disparity ``shift``)."""
    rng = np.random.default_rng(0)
    blocks = rng.integers(0, 256, (shape[0] // 2, (shape[1] + shift) // 2 + 1), dtype=np.uint8)
    scene = np.kron(blocks, np.ones((2, 2), np.uint8))[: shape[0]]
    left = scene[:, : shape[1]]
    right = scene[:, shift : shift + shape[1]]  # left's column u is column u - shift here
    return np.ascontiguousarray(left), np.ascontiguousarray(right)


@pytest.mark.parametrize("shift", [7, 20])
def test_a_known_shift_gives_its_disparity_and_depth(shift):
    left, right = _shifted_pair(shift)
    disparity = disparity_sgbm(left, right, SGBMParams(num_disparities=32))
    valid = np.isfinite(disparity)
    assert valid[:, 40:].mean() > 0.9  # all but the left band the search cannot match
    np.testing.assert_allclose(np.median(disparity[valid]), shift, atol=0.1)
    depth = disparity_to_depth(disparity, fx=200.0, baseline=0.05)
    np.testing.assert_allclose(np.median(depth[valid]), 200.0 * 0.05 / shift, rtol=0.02)
    assert (depth[~valid] == 0).all()


def test_uniform_images_give_no_points():
    grey = np.full((48, 96, 3), 128, np.uint8)
    calibration = StereoCalibration(fx=100.0, cx=47.5, cy=23.5, baseline=0.06)
    assert stereo_to_cloud(grey, grey, calibration, SGBMParams(num_disparities=16)).shape == (0, 3)


@pytest.fixture(scope="module")
def rendered():
    """A textured box on the table seen by a stereo pair and a depth camera at the left eye."""
    from grasplens.objects import load_object
    from grasplens.sim import parse_context
    from grasplens.sim.camera import (
        CameraIntrinsics,
        camera_scene,
        look_at,
        render_depth,
        render_stereo,
    )

    scene = camera_scene(load_object("box:0.06x0.08x0.1"), parse_context("table:0"))
    camera = CameraIntrinsics.from_fovy(160, 120)
    pose = look_at((0.25, 0.15, 0.3), (0.0, 0.0, 0.03))
    try:
        depth = render_depth(scene.model, scene.data, camera, pose)
        pair = render_stereo(scene.model, scene.data, camera, pose, baseline=0.06)
    except Exception as exc:  # SimulationError without OpenGL
        pytest.skip(f"no OpenGL: {exc}")
    return depth, pair


def test_the_stereo_cloud_agrees_with_the_rendered_depth(rendered):
    depth, pair = rendered
    k = pair.intrinsics
    calibration = StereoCalibration(fx=k.fx, cx=k.cx, cy=k.cy, baseline=pair.baseline)
    params = SGBMParams(num_disparities=48)  # nearest 0.18 m at fx 145 px, baseline 6 cm
    disparity = disparity_sgbm(pair.left, pair.right, params)
    stereo_depth = disparity_to_depth(disparity, calibration.fx, calibration.baseline)
    both = (stereo_depth > 0) & (depth > 0)
    assert both.mean() > 0.6  # all but the unmatched left band and a few edges
    error = np.abs(stereo_depth - depth)[both]
    # Measured at 160 x 120 (0.31-0.79 m, ~1/145 rad per pixel): median 1.8 mm, 90 % within
    # 6.4 mm, 99 % within 15 mm; the rest are mismatches at the box's silhouette.
    assert np.median(error) < 3e-3
    assert np.percentile(error, 90) < 1e-2
    cloud = stereo_to_cloud(pair.left, pair.right, calibration, params)
    assert len(cloud) == both.sum() + ((stereo_depth > 0) & (depth == 0)).sum()
    # The object is seen: points above the table (world z > 1 cm) near the box's top.
    world = stereo_to_cloud(
        pair.left, pair.right, calibration, params, pose_world_cam=pair.pose_world_left
    )
    top = world[np.abs(world[:, 2] - 0.06) < 5e-3]
    assert len(top) > 100 and np.abs(top[:, :2]).max() < 0.06


def test_calibration_is_read_from_json(tmp_path):
    path = tmp_path / "calib.json"
    path.write_text(json.dumps({"fx": 500, "cx": 319.5, "cy": 239.5, "baseline": 0.068}))
    calibration = read_stereo_calibration(path)
    assert calibration == StereoCalibration(500, 319.5, 239.5, 0.068)
    assert calibration.intrinsics.fy == 500


@pytest.mark.parametrize(
    ("content", "match"),
    [
        ("nope", "is not readable JSON"),
        ("3", "holds a int; expected an object"),
        ('{"fx": 5, "cx": 1, "cy": 1}', "lacks baseline"),
        ('{"fx": 5, "cx": 1, "cy": 1, "baseline": 0.1, "b": 1}', "unknown keys b"),
        ('{"fx": 5, "cx": 1, "cy": 1, "baseline": -0.1}', "baseline=-0.1; expected a positive"),
        ('{"fx": 0, "cx": 1, "cy": 1, "baseline": 0.1}', "fx=0; expected a positive focal"),
    ],
)
def test_bad_calibration_files_are_refused_naming_file_and_value(tmp_path, content, match):
    path = tmp_path / "calib.json"
    path.write_text(content)
    with pytest.raises(PerceptionError, match="calib.json") as info:
        read_stereo_calibration(path)
    assert info.match(match)
    with pytest.raises(PerceptionError, match="missing.json' does not exist"):
        read_stereo_calibration(tmp_path / "missing.json")


@pytest.mark.parametrize(
    ("settings", "match"),
    [
        ({"num_disparities": 40}, "num_disparities=40; expected a positive multiple of 16"),
        ({"block_size": 4}, "block_size=4; expected an odd number"),
        ({"mode": "fast"}, "mode='fast'; expected one of 3way, hh, sgbm"),
        ({"p1": 100, "p2": 50}, "p1=100, p2=50; expected 0 <= p1 < p2"),
    ],
)
def test_bad_matcher_settings_are_refused(settings, match):
    with pytest.raises(PerceptionError, match=match):
        SGBMParams(**settings)


def test_pairs_of_different_sizes_or_types_are_refused(tmp_path):
    left, right = _shifted_pair(5)
    with pytest.raises(PerceptionError, match="differ in shape"):
        disparity_sgbm(left, right[:, :-1])
    with pytest.raises(PerceptionError, match="left stereo image is float64"):
        disparity_sgbm(left.astype(float), right)
    cv2.imwrite(str(tmp_path / "l.png"), left)
    cv2.imwrite(str(tmp_path / "r.png"), right[:, :-2])
    with pytest.raises(PerceptionError, match="l.png' and .*r.png' differ in size"):
        read_stereo_pair(tmp_path / "l.png", tmp_path / "r.png")
    with pytest.raises(PerceptionError, match="x.png' does not exist or is not an image"):
        read_stereo_pair(tmp_path / "x.png", tmp_path / "r.png")
    cv2.imwrite(str(tmp_path / "r.png"), right)
    a, b = read_stereo_pair(tmp_path / "l.png", tmp_path / "r.png")
    assert a.shape == b.shape == (*left.shape, 3)


def test_images_too_narrow_for_the_disparity_search_are_refused_by_name():
    left, right = _shifted_pair(5, shape=(40, 64))
    with pytest.raises(
        PerceptionError, match=r"64 pixels wide; .*num_disparities=64 .*at least 67"
    ):
        disparity_sgbm(left, right, SGBMParams(num_disparities=64, block_size=5))
    calibration = StereoCalibration(fx=100.0, cx=31.5, cy=19.5, baseline=0.06)
    with pytest.raises(PerceptionError, match="smaller num_disparities"):
        stereo_to_cloud(left, right, calibration)
    # one column more than needed is matched
    assert disparity_sgbm(left[:, :35], right[:, :35], SGBMParams(num_disparities=32)).shape == (
        40,
        35,
    )


def test_images_of_other_channel_counts_or_types_are_refused():
    left, right = _shifted_pair(5)
    rgba = np.dstack([left] * 4)
    with pytest.raises(
        PerceptionError, match=r"left stereo image is uint8 of shape \(96, 160, 4\)"
    ):
        disparity_sgbm(rgba, rgba)
    with pytest.raises(PerceptionError, match="left stereo image is a list; expected a numpy"):
        disparity_sgbm(left.tolist(), right)


@pytest.mark.parametrize(
    ("fx", "baseline", "match"),
    [(-200.0, 0.05, "fx=-200.0"), (200.0, 0.0, "baseline=0.0"), (np.nan, 0.05, "fx=nan")],
)
def test_disparity_to_depth_refuses_a_non_positive_focal_length_or_baseline(fx, baseline, match):
    with pytest.raises(PerceptionError, match=match):
        disparity_to_depth(np.full((2, 2), 4.0), fx=fx, baseline=baseline)


@pytest.mark.parametrize(
    ("settings", "match"),
    [
        ({"num_disparities": 32.0}, "num_disparities=32.0; expected an integer"),
        ({"block_size": True}, "block_size=True; expected an integer"),
        ({"p1": 1.5}, "p1=1.5; expected an integer or None"),
    ],
)
def test_non_integer_matcher_settings_are_refused(settings, match):
    with pytest.raises(PerceptionError, match=match):
        SGBMParams(**settings)


def test_a_missing_stereo_image_is_one_error_without_opencvs_own_warning(tmp_path, capfd):
    from grasplens.perception.stereo import read_stereo_pair

    with pytest.raises(PerceptionError, match=r"nosuch\.png' does not exist"):
        read_stereo_pair(tmp_path / "nosuch.png", tmp_path / "nosuch.png")
    assert capfd.readouterr().err == ""  # OpenCV prints "[ WARN:0@...] ... can't open/read file"

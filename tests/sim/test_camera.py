"""The virtual camera: metric depth, exact pinhole projection, seeded noise, clear errors."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap

os.environ.setdefault("MUJOCO_GL", "egl")  # effective only if mujoco is not imported yet

import mujoco  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from grasplens.errors import ConfigError  # noqa: E402
from grasplens.geometry.se3 import SE3  # noqa: E402
from grasplens.grippers import PG70  # noqa: E402
from grasplens.objects import load_object  # noqa: E402
from grasplens.perception.depth import Intrinsics, depth_to_cloud  # noqa: E402
from grasplens.sim import build_scene, parse_context  # noqa: E402
from grasplens.sim.camera import (  # noqa: E402
    CameraIntrinsics,
    DepthNoise,
    add_depth_noise,
    camera_scene,
    depth_from_buffer,
    look_at,
    render_depth,
    render_rgb,
    render_stereo,
)
from grasplens.sim.scene import free_joint_qpos  # noqa: E402

BOX = "box:0.06x0.08x0.1"  # lies on its 8 x 10 cm face, 6 cm high, centred over the origin
VIEW = look_at((0.25, 0.15, 0.3), (0.0, 0.0, 0.03))  # from the front right, above


needs_gl = pytest.mark.needs_gl


def _plane_with_markers(markers=()) -> tuple[mujoco.MjModel, mujoco.MjData]:
    """The plane z = 0 and small blocks (1 cm half-side, top at z = 2 cm) at (x, y) markers."""
    spec = mujoco.MjSpec()
    spec.worldbody.add_geom(type=mujoco.mjtGeom.mjGEOM_PLANE, size=[0, 0, 1])
    for x, y in markers:
        spec.worldbody.add_geom(
            type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.01, 0.01, 0.01], pos=[x, y, 0.01]
        )
    model = spec.compile()
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    return model, data


def _box_distance(points: np.ndarray, model, data, geom: int) -> np.ndarray:
    """(n,) m: unsigned distance of world points to the surface of box geom ``geom``."""
    rot = data.geom_xmat[geom].reshape(3, 3)
    local = np.abs((points - data.geom_xpos[geom]) @ rot) - model.geom_size[geom]
    outside = np.linalg.norm(np.maximum(local, 0.0), axis=1)
    return np.abs(outside + np.minimum(local.max(axis=1), 0.0))


@pytest.fixture(scope="module")
def box_scene():
    return camera_scene(load_object(BOX), parse_context("table:0"))


def test_buffer_conversion_inverts_the_reversed_projection():
    near, far = 0.004, 20.0
    z = np.array([[near, 0.05, 0.3, 1.0, 7.5, far * 0.999]])
    # Reversed-Z window depth of a perspective projection: 1 at near, 0 at far.
    buffer = near * (far - z) / (z * (far - near))
    np.testing.assert_allclose(depth_from_buffer(buffer, near, far), z, rtol=1e-6)
    assert depth_from_buffer(np.zeros((1, 2)), near, far).tolist() == [[0.0, 0.0]]  # far: none
    assert depth_from_buffer(np.ones((1, 1)), near, far)[0, 0] == pytest.approx(near)


@needs_gl
@pytest.mark.parametrize("height", [0.3, 0.8, 1.5])
def test_depth_of_a_plane_at_a_known_distance_within_a_millimetre(height):
    model, data = _plane_with_markers()
    camera = CameraIntrinsics(160, 120, fx=140.0, fy=150.0, cx=70.0, cy=65.0)  # off-centre
    pose = look_at((0.02, -0.01, height), (0.02, -0.01, 0.0), up=(0.0, 1.0, 0.0))
    depth = render_depth(model, data, camera, pose)
    assert depth.shape == (120, 160) and depth.dtype == np.float32
    np.testing.assert_allclose(depth, height, atol=1e-3)


@needs_gl
def test_a_tilted_view_of_a_plane_has_the_depth_of_each_pixels_ray():
    model, data = _plane_with_markers()
    camera = CameraIntrinsics.from_fovy(160, 120, 50.0)
    pose = look_at((0.4, -0.3, 0.5), (0.0, 0.0, 0.0))
    depth = render_depth(model, data, camera, pose)
    v, u = np.mgrid[0:120, 0:160]
    rays_cam = np.stack([(u - camera.cx) / camera.fx, (v - camera.cy) / camera.fy, np.ones_like(u)])
    rays_world = np.einsum("ij,jhw->ihw", pose.rotation, rays_cam)
    expected = -pose.translation[2] / rays_world[2]  # z-depth where the ray meets z = 0
    hit = expected > 0
    np.testing.assert_allclose(depth[hit], expected[hit], atol=1e-3)


@needs_gl
def test_points_land_on_the_pixels_the_pinhole_model_gives():
    markers = [(0.1, 0.05), (-0.12, 0.0), (0.0, -0.08)]
    model, data = _plane_with_markers(markers)
    camera = CameraIntrinsics(160, 120, fx=150.0, fy=130.0, cx=60.0, cy=50.0)
    pose = look_at((0.0, 0.0, 0.6), (0.0, 0.0, 0.0), up=(0.0, 1.0, 0.0))
    depth = render_depth(model, data, camera, pose)
    seen = np.abs(depth - 0.58) < 1e-4  # the blocks' tops, 2 cm above the plane
    # Where the pinhole model puts them: pixels whose centre's ray meets z = 2 cm in a top.
    v, u = np.mgrid[0:120, 0:160]
    rays = np.stack([(u - camera.cx) / camera.fx, (v - camera.cy) / camera.fy, np.ones(u.shape)])
    rays_world = np.einsum("ij,jhw->ihw", pose.rotation, rays)
    scale = (0.02 - pose.translation[2]) / rays_world[2]
    x, y = (pose.translation[i] + scale * rays_world[i] for i in (0, 1))
    expected = np.zeros_like(seen)
    for mx, my in markers:
        expected |= (np.abs(x - mx) < 0.01) & (np.abs(y - my) < 0.01)
    assert expected.sum() > 3 * 9
    assert (seen != expected).sum() <= 2  # a pixel centre exactly on an edge may go either way


@needs_gl
def test_a_box_on_the_table_gives_points_on_its_visible_faces_or_the_table(box_scene):
    model, data = box_scene.model, box_scene.data
    camera = CameraIntrinsics.from_fovy(160, 120)
    depth = render_depth(model, data, camera, VIEW)
    k = camera
    points = depth_to_cloud(depth, Intrinsics(k.fx, k.fy, k.cx, k.cy), pose_world_cam=VIEW)
    box = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "object_geom0")
    to_box = _box_distance(points, model, data, box)
    to_table = np.abs(points[:, 2])
    assert np.minimum(to_box, to_table).max() < 2e-3
    on_box = points[to_box < to_table]
    assert len(on_box) > 500
    # Seen from +x, +y, above: the top and the +x and +y sides, never the -x or -y sides.
    half = np.abs(data.geom_xmat[box].reshape(3, 3)) @ model.geom_size[box]  # world axes
    local = on_box - data.geom_xpos[box]
    inside = np.abs(local) < half - 2e-3  # (n, 3): away from the edges along each axis
    assert (inside[:, 0] & inside[:, 1]).sum() > 100  # on the top
    for axis, other in ((0, 1), (1, 0)):
        on_face = inside[:, other] & inside[:, 2]
        assert (on_face & (local[:, axis] > 0)).sum() > 50
        assert not (on_face & (local[:, axis] < 0)).any()


@needs_gl
def test_a_simulation_scene_renders_without_its_gripper():
    obj = load_object(BOX)
    scene = build_scene(obj, PG70, parse_context("table:0"))
    address = scene.object_qpos
    scene.data.qpos[address : address + 7] = free_joint_qpos(scene.com_obj, scene.pose_world_obj)
    mujoco.mj_forward(scene.model, scene.data)
    camera = CameraIntrinsics.from_fovy(80, 60)
    with_gripper = render_depth(scene.model, scene.data, camera, VIEW, groups=(0, 1, 2))
    plain = render_depth(scene.model, scene.data, camera, VIEW)
    textured = camera_scene(obj, parse_context("table:0"))
    np.testing.assert_allclose(
        plain, render_depth(textured.model, textured.data, camera, VIEW), atol=1e-4
    )
    assert not np.allclose(with_gripper, plain, atol=1e-3)  # the jaw at its base pose is seen


@needs_gl
def test_the_stereo_pair_is_rectified_and_textured(box_scene):
    camera = CameraIntrinsics.from_fovy(160, 120)
    pair = render_stereo(box_scene.model, box_scene.data, camera, VIEW, 0.06)
    assert pair.left.shape == pair.right.shape == (120, 160, 3) and pair.left.dtype == np.uint8

    def texture(image):  # mean step between neighbouring pixels on the table (top rows)
        return np.abs(np.diff(image[:30].astype(int), axis=1)).mean()

    assert texture(pair.left) > 10  # the matcher's texture, not uniform colour
    right_pose = VIEW @ SE3(pos=(0.06, 0.0, 0.0))
    np.testing.assert_array_equal(
        pair.right, render_rgb(box_scene.model, box_scene.data, camera, right_pose)
    )
    plain = camera_scene(load_object(BOX), parse_context("table:0"), textured=False)
    assert texture(render_rgb(plain.model, plain.data, camera, VIEW)) < 1


def test_noise_grows_with_depth_squared_and_is_seeded():
    depth = np.full((200, 200), 0.5, dtype=np.float32)
    depth[100:] = 1.0
    depth[:5, :5] = 0.0  # no measurement stays none
    noise = DepthNoise(sigma_at_1m=0.004, dropout=0.1)
    noisy = add_depth_noise(depth, noise, rng=7)
    np.testing.assert_array_equal(noisy, add_depth_noise(depth, noise, rng=7))
    assert not np.array_equal(noisy, add_depth_noise(depth, noise, rng=8))
    assert (noisy[:5, :5] == 0).all()
    kept = noisy > 0
    assert kept.mean() == pytest.approx(0.9, abs=0.01)
    for rows, z in ((slice(5, 100), 0.5), (slice(100, 200), 1.0)):
        error = (noisy[rows] - depth[rows])[kept[rows]]
        assert error.std() == pytest.approx(0.004 * z**2, rel=0.05)
    generator = np.random.default_rng(3)
    assert np.array_equal(
        add_depth_noise(depth, noise, generator), add_depth_noise(depth, noise, 3)
    )


@needs_gl
def test_rendered_noise_is_seeded(box_scene):
    camera = CameraIntrinsics.from_fovy(80, 60)
    noise = DepthNoise(sigma_at_1m=0.002, dropout=0.05)
    a, b, c = (
        render_depth(box_scene.model, box_scene.data, camera, VIEW, noise=noise, rng=seed)
        for seed in (1, 1, 2)
    )
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)


_NO_GL = textwrap.dedent(
    """
    from grasplens.errors import SimulationError
    from grasplens.objects import load_object
    from grasplens.sim import parse_context
    from grasplens.sim.camera import CameraIntrinsics, camera_scene, look_at, render_depth
    scene = camera_scene(load_object("box"), parse_context("table:0"))
    try:
        render_depth(scene.model, scene.data, CameraIntrinsics.from_fovy(32, 24),
                     look_at((0.3, 0.0, 0.3), (0.0, 0.0, 0.0)))
    except SimulationError as exc:
        print(exc)
    """
)


def test_without_opengl_the_error_names_mujoco_gl_egl():
    env = dict(os.environ, MUJOCO_GL="disable")
    done = subprocess.run(
        [sys.executable, "-c", _NO_GL], env=env, capture_output=True, text=True, timeout=120
    )
    assert done.returncode == 0, done.stderr[-2000:]
    assert "cannot render a camera image" in done.stdout
    assert "MUJOCO_GL='disable'" in done.stdout and "set MUJOCO_GL=egl" in done.stdout


@pytest.mark.parametrize(
    ("make", "match"),
    [
        (lambda: CameraIntrinsics(0, 120, 100.0, 100.0, 80.0, 60.0), "width=0"),
        (lambda: CameraIntrinsics(160, 120, -1.0, 100.0, 80.0, 60.0), "fx=-1.0"),
        (lambda: CameraIntrinsics(160, 120, 100.0, 100.0, float("nan"), 60.0), "cx=nan"),
        (lambda: CameraIntrinsics.from_fovy(160, 120, 180.0), "fovy=180.0"),
        (lambda: DepthNoise(sigma_at_1m=-0.001), "sigma_at_1m=-0.001"),
        (lambda: DepthNoise(dropout=1.0), "dropout=1.0"),
        (lambda: look_at((0, 0, 1), (0, 0, 1)), "is at its target"),
        (lambda: look_at((0, 0, 1), (0, 0, 0)), "along its up vector"),
    ],
)
def test_invalid_settings_are_refused(make, match):
    with pytest.raises(ConfigError, match=match):
        make()


def test_invalid_baseline_and_texel_are_refused(box_scene):
    camera = CameraIntrinsics.from_fovy(16, 12)
    with pytest.raises(ConfigError, match="baseline=0.0"):
        render_stereo(box_scene.model, box_scene.data, camera, VIEW, 0.0)
    with pytest.raises(ConfigError, match="image_noise=-1"):
        render_stereo(box_scene.model, box_scene.data, camera, VIEW, 0.05, image_noise=-1)
    with pytest.raises(ConfigError, match="texel=0"):
        camera_scene(load_object(BOX), parse_context("table:0"), texel=0)

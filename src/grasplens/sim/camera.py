"""A virtual pinhole camera in the simulator: depth images and rectified stereo pairs (seed 002).

What a robot's camera gives of an object on a table: :func:`render_depth` renders a depth image
(metres along the optical axis, float32, 0 where nothing was hit) of a compiled MuJoCo model with
MuJoCo's offscreen OpenGL renderer, :func:`render_rgb` a colour image, :func:`render_stereo` a
rectified pair (two cameras with the same intrinsics and parallel axes, the right one
``baseline`` metres along the left one's +x). :func:`camera_scene` builds a scene for them: the
context's elements and the object at rest where the context puts it, no gripper, and a seeded
random grey-block texture on every geom, because a stereo matcher finds nothing on uniform
colours. Any compiled model works (e.g. ``build_scene(...).model`` with its ``data`` after
``mj_forward``); only geom groups :data:`VISIBLE_GROUPS` (object and environment) are drawn, so
a gripper left at its base pose does not hide the object. Not for pictures for people (see
:mod:`grasplens.sim.render`) nor for turning images into clouds (``grasplens.perception``).

Frames: the camera frame is OpenCV's (x right, y down, z forward, along the optical axis); a
pixel (u, v) is column u, row v from the top-left, with pixel centres at integers, so a point
(x, y, z) of the camera frame lands at u = fx x / z + cx, v = fy y / z + cy. ``pose_world_cam``
is the camera's pose in the world (:func:`look_at` makes one). Any fx, fy, cx, cy are rendered
exactly: the frustum of MuJoCo's OpenGL camera is set from them.

Depth: MuJoCo's depth buffer is read reversed (``mjDEPTH_ZEROFAR``: 1 at the near plane, 0 at
the far one) and converted with the model's clip planes n = ``vis.map.znear`` x ``stat.extent``
and f = ``vis.map.zfar`` x ``stat.extent`` by z = n f / (n + d (f - n))
(:func:`depth_from_buffer`): d = 1 gives n, d = 0 gives f, and pixels at the far plane (nothing
hit) become 0. Noise (:class:`DepthNoise`) is Gaussian with a standard deviation growing with
depth², plus dropped pixels (set to 0), drawn from one seeded numpy Generator.

Without an OpenGL context (``MUJOCO_GL`` unset on a machine without a display,
``MUJOCO_GL=disable``, no EGL) these functions raise :class:`~grasplens.errors.SimulationError`
naming ``MUJOCO_GL=egl``: unlike the view from below there is no drawn fallback, as a drawing
has no depth. ``MUJOCO_GL`` defaults to ``egl`` here when this module is imported before mujoco.
"""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

from collections.abc import Iterator, Sequence  # noqa: E402
from contextlib import contextmanager  # noqa: E402
from dataclasses import dataclass  # noqa: E402
from typing import TYPE_CHECKING  # noqa: E402

import mujoco  # noqa: E402
import mujoco.gl_context  # noqa: E402
import numpy as np  # noqa: E402
from numpy.typing import ArrayLike  # noqa: E402

from grasplens._numbers import is_number
from grasplens.errors import ConfigError, SimulationError  # noqa: E402
from grasplens.geometry.se3 import SE3  # noqa: E402
from grasplens.grippers.base import ENV_GROUP, OBJECT_GROUP  # noqa: E402
from grasplens.sim import render  # noqa: E402
from grasplens.sim.contexts import Context  # noqa: E402
from grasplens.sim.scene import (  # noqa: E402
    SimOptions,
    _add_environment,
    _add_object,
    free_joint_qpos,
    object_pose_in_context,
)

if TYPE_CHECKING:
    from grasplens.objects.model import ObjectModel

__all__ = [
    "NO_NOISE",
    "STRUCTURED_LIGHT_NOISE",
    "VISIBLE_GROUPS",
    "CameraIntrinsics",
    "CameraScene",
    "DepthNoise",
    "StereoPair",
    "add_depth_noise",
    "camera_scene",
    "depth_from_buffer",
    "look_at",
    "render_depth",
    "render_rgb",
    "render_stereo",
]

#: Geom groups the camera draws: the object and the environment (not the gripper, group 1).
VISIBLE_GROUPS: tuple[int, ...] = (OBJECT_GROUP, ENV_GROUP)
_TEXTURE_PIXELS = 256  # side of each procedural texture image
_TEXTURE_BLOCK = 8  # texture pixels per grey block: 32 x 32 blocks per image


@dataclass(frozen=True)
class CameraIntrinsics:
    """A pinhole camera's image size and intrinsics (OpenCV convention, see the module).

    width, height : pixels. fx, fy : focal lengths, pixels. cx, cy : principal point, pixels
    (the image centre is ((width - 1) / 2, (height - 1) / 2)).
    """

    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float

    def __post_init__(self) -> None:
        for name in ("width", "height"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ConfigError(f"camera {name}={value!r}; expected a positive integer (pixels)")
        for name in ("fx", "fy"):
            value = getattr(self, name)
            if not (is_number(value) and np.isfinite(value) and value > 0):
                raise ConfigError(
                    f"camera {name}={value!r}; expected a positive focal length in pixels"
                )
        for name in ("cx", "cy"):
            value = getattr(self, name)
            if not (is_number(value) and np.isfinite(value)):
                raise ConfigError(f"camera {name}={value!r}; expected a finite number of pixels")

    @classmethod
    def from_fovy(cls, width: int, height: int, fovy_deg: float = 45.0) -> CameraIntrinsics:
        """Square pixels, principal point at the image centre, vertical field of view in degrees."""
        if not (is_number(fovy_deg) and 0 < fovy_deg < 180):
            raise ConfigError(f"camera fovy={fovy_deg!r} degrees; expected between 0 and 180")
        f = (height / 2) / np.tan(np.deg2rad(fovy_deg) / 2)
        return cls(width, height, float(f), float(f), (width - 1) / 2, (height - 1) / 2)

    @property
    def matrix(self) -> np.ndarray:
        """(3, 3) float: K = [[fx, 0, cx], [0, fy, cy], [0, 0, 1]]."""
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])


@dataclass(frozen=True)
class DepthNoise:
    """Noise of a depth image: Gaussian with std ``sigma_at_1m`` x z² (z in m), then dropped pixels.

    sigma_at_1m : m, the standard deviation at 1 m depth (at 0.5 m it is a quarter of it).
    dropout : fraction of pixels set to 0 (no measurement), in [0, 1).
    """

    sigma_at_1m: float = 0.0
    dropout: float = 0.0

    def __post_init__(self) -> None:
        if not (is_number(self.sigma_at_1m) and np.isfinite(self.sigma_at_1m)):
            raise ConfigError(f"depth noise sigma_at_1m={self.sigma_at_1m!r}; expected >= 0 m")
        if self.sigma_at_1m < 0:
            raise ConfigError(f"depth noise sigma_at_1m={self.sigma_at_1m!r}; expected >= 0 m")
        if not (is_number(self.dropout) and 0 <= self.dropout < 1):
            raise ConfigError(f"depth noise dropout={self.dropout!r}; expected in [0, 1)")


#: No noise: the rendered depth as it is.
NO_NOISE = DepthNoise()
#: Of the order of a structured-light sensor (Kinect-like): 1.5 mm at 1 m, 2 % of pixels lost.
STRUCTURED_LIGHT_NOISE = DepthNoise(sigma_at_1m=0.0015, dropout=0.02)


@dataclass(frozen=True, eq=False)
class StereoPair:
    """A rectified stereo pair and its calibration.

    left, right : (height, width, 3) uint8 RGB. intrinsics : both cameras'. baseline : m, the
    right camera's offset along the left camera's +x. pose_world_left : the left camera's pose.
    """

    left: np.ndarray
    right: np.ndarray
    intrinsics: CameraIntrinsics
    baseline: float
    pose_world_left: SE3


@dataclass(frozen=True, eq=False)
class CameraScene:
    """A compiled scene for the camera: model, data (at rest, kinematics done), object pose."""

    model: mujoco.MjModel
    data: mujoco.MjData
    pose_world_obj: SE3


def look_at(eye: ArrayLike, target: ArrayLike, up: ArrayLike = (0.0, 0.0, 1.0)) -> SE3:
    """pose_world_cam of a camera at ``eye`` looking at ``target`` (both (3,) m, world frame).

    The camera's z axis points at the target and its y axis (image down) is as close to -``up``
    as possible, so ``up`` appears at the top of the image.
    """
    eye_w, target_w, up_w = (np.asarray(v, dtype=float).reshape(3) for v in (eye, target, up))
    forward = target_w - eye_w
    if np.linalg.norm(forward) < 1e-9:
        raise ConfigError(f"camera eye {eye_w.tolist()} is at its target; expected apart")
    z = forward / np.linalg.norm(forward)
    x = np.cross(z, up_w)
    if np.linalg.norm(x) < 1e-9:
        raise ConfigError(
            f"camera looks along its up vector {up_w.tolist()}; pass another up (e.g. (0, 1, 0))"
        )
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    matrix = np.eye(4)
    matrix[:3, :3] = np.column_stack([x, y, z])
    matrix[:3, 3] = eye_w
    return SE3.from_matrix(matrix)


def depth_from_buffer(buffer: np.ndarray, near: float, far: float) -> np.ndarray:
    """Metric depth from MuJoCo's reversed depth buffer: z = n f / (n + d (f - n)).

    buffer : (h, w) float in [0, 1], 1 at the near plane, 0 at the far one (``mjDEPTH_ZEROFAR``).
    near, far : m, the clip planes. Returns (h, w) float32, m along the optical axis; 0 where
    the buffer is at the far plane (nothing hit).
    """
    d = np.asarray(buffer, dtype=np.float64)
    z = near * far / (near + d * (far - near))
    z[d <= 0.0] = 0.0
    return z.astype(np.float32)


def add_depth_noise(
    depth: np.ndarray, noise: DepthNoise, rng: np.random.Generator | int = 0
) -> np.ndarray:
    """``depth`` (h, w) float, m, 0 = missing, with ``noise``; the same seed gives the same image.

    Both draws cover the whole image in a fixed order (normal, then uniform), so the noise of a
    pixel depends only on the seed and the image size. A pixel the noise pushes to z <= 0 is
    missing (0).
    """
    generator = np.random.default_rng(rng)
    z = np.asarray(depth, dtype=np.float64)
    valid = z > 0
    noisy = z + generator.standard_normal(z.shape) * (noise.sigma_at_1m * z**2)
    dropped = generator.random(z.shape) < noise.dropout
    noisy[~valid | dropped | (noisy <= 0)] = 0.0
    return noisy.astype(np.float32)


def _no_gl_error(reason: str) -> SimulationError:
    return SimulationError(
        f"cannot render a camera image: no OpenGL context ({reason}); set MUJOCO_GL=egl (or "
        "osmesa) in the environment before Python starts, so MuJoCo renders offscreen without "
        "a display (a depth image has no drawn fallback)"
    )


@contextmanager
def _offscreen(model: mujoco.MjModel, intrinsics: CameraIntrinsics) -> Iterator[mujoco.MjrContext]:
    """An offscreen MuJoCo context for images of ``intrinsics``' size, freed on exit.

    The model's offscreen buffer size and multisampling are changed only while the context is
    made (and restored): without multisampling every pixel is the scene at its centre, as the
    pinhole model says.
    """
    reason = render.gl_unavailable_reason()
    if reason is not None:
        raise _no_gl_error(reason)
    vis = model.vis
    saved = (vis.global_.offwidth, vis.global_.offheight, vis.quality.offsamples)
    gl = None
    try:
        gl = mujoco.gl_context.GLContext(intrinsics.width, intrinsics.height)
        gl.make_current()
        vis.global_.offwidth = max(saved[0], intrinsics.width)
        vis.global_.offheight = max(saved[1], intrinsics.height)
        vis.quality.offsamples = 0
        context = mujoco.MjrContext(model, mujoco.mjtFontScale.mjFONTSCALE_100)
    except mujoco.FatalError as exc:  # inside mjr_makeContext: this process's GL is unusable
        if gl is not None:
            gl.free()
        raise _no_gl_error(
            render._FAILED_CONTEXT.setdefault("reason", f"{type(exc).__name__}: {exc}")
        ) from exc
    except Exception as exc:  # EGL/OSMesa missing, no device
        if gl is not None:
            gl.free()
        raise _no_gl_error(f"{type(exc).__name__}: {exc}") from exc
    finally:
        vis.global_.offwidth, vis.global_.offheight, vis.quality.offsamples = saved
    try:
        mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN, context)
        context.readDepthMap = mujoco.mjtDepthMap.mjDEPTH_ZEROFAR
        yield context
    finally:
        context.free()
        gl.free()


def _clip_planes(model: mujoco.MjModel) -> tuple[float, float]:
    extent = float(model.stat.extent)
    return float(model.vis.map.znear) * extent, float(model.vis.map.zfar) * extent


def _draw(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    context: mujoco.MjrContext,
    intrinsics: CameraIntrinsics,
    pose_world_cam: SE3,
    groups: Sequence[int],
) -> tuple[np.ndarray, np.ndarray]:
    """One frame: (h, w, 3) uint8 RGB and (h, w) float32 reversed depth buffer, top row first."""
    option = mujoco.MjvOption()
    option.geomgroup[:] = [1 if g in groups else 0 for g in range(len(option.geomgroup))]
    scene = mujoco.MjvScene(model, maxgeom=max(1000, 2 * model.ngeom))
    rot = pose_world_cam.rotation
    eye, forward, up = pose_world_cam.translation, rot[:, 2], -rot[:, 1]
    # A free camera on the same ray, so MuJoCo's headlight shines along the optical axis; the
    # exact pose and the frustum are then set on the GL cameras.
    free = mujoco.MjvCamera()
    free.type = mujoco.mjtCamera.mjCAMERA_FREE
    free.lookat[:] = eye + forward
    free.distance = 1.0
    free.azimuth = float(np.degrees(np.arctan2(forward[1], forward[0])))
    free.elevation = float(np.degrees(np.arcsin(np.clip(forward[2], -1.0, 1.0))))
    mujoco.mjv_updateScene(model, data, option, None, free, mujoco.mjtCatBit.mjCAT_ALL, scene)
    near, far = _clip_planes(model)
    w, h = intrinsics.width, intrinsics.height
    # Image edges at u = -1/2 and w - 1/2 (pixel centres at integers), mapped onto the near
    # plane of MuJoCo's frustum (x right, y up). frustum_width, when not 0, is the horizontal
    # half-width (left, right = centre -/+ it); 0 would take it from the aspect (fx = fy only).
    for gl_camera in scene.camera:
        gl_camera.pos[:] = eye
        gl_camera.forward[:] = forward
        gl_camera.up[:] = up
        gl_camera.frustum_near = near
        gl_camera.frustum_far = far
        gl_camera.frustum_center = near * ((w - 1) / 2 - intrinsics.cx) / intrinsics.fx
        gl_camera.frustum_top = near * (intrinsics.cy + 0.5) / intrinsics.fy
        gl_camera.frustum_bottom = -near * (h - 0.5 - intrinsics.cy) / intrinsics.fy
        gl_camera.frustum_width = near * w / (2 * intrinsics.fx)
        gl_camera.orthographic = 0
    scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = 0  # shadows move with the headlight
    scene.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = 0
    rect = mujoco.MjrRect(0, 0, w, h)
    mujoco.mjr_render(rect, scene, context)
    rgb = np.empty((h, w, 3), dtype=np.uint8)
    depth = np.empty((h, w), dtype=np.float32)
    mujoco.mjr_readPixels(rgb, depth, rect, context)
    return np.flipud(rgb).copy(), np.flipud(depth).copy()  # OpenGL's rows start at the bottom


def render_depth(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    intrinsics: CameraIntrinsics,
    pose_world_cam: SE3,
    *,
    noise: DepthNoise = NO_NOISE,
    rng: np.random.Generator | int = 0,
    groups: Sequence[int] = VISIBLE_GROUPS,
) -> np.ndarray:
    """The depth image of ``model`` in state ``data`` (kinematics done, e.g. by mj_forward).

    Returns (height, width) float32, m along the camera's optical axis (z of the camera frame),
    0 where nothing was hit or a pixel was dropped. ``noise`` is drawn from ``rng`` (a seed or a
    Generator). Raises SimulationError without OpenGL (the message names MUJOCO_GL=egl).
    """
    with _offscreen(model, intrinsics) as context:
        _, buffer = _draw(model, data, context, intrinsics, pose_world_cam, groups)
    depth = depth_from_buffer(buffer, *_clip_planes(model))
    if noise == NO_NOISE:
        return depth
    return add_depth_noise(depth, noise, rng)


def render_rgb(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    intrinsics: CameraIntrinsics,
    pose_world_cam: SE3,
    *,
    groups: Sequence[int] = VISIBLE_GROUPS,
) -> np.ndarray:
    """The colour image of ``model`` in state ``data``: (height, width, 3) uint8 RGB."""
    with _offscreen(model, intrinsics) as context:
        rgb, _ = _draw(model, data, context, intrinsics, pose_world_cam, groups)
    return rgb


def render_stereo(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    intrinsics: CameraIntrinsics,
    pose_world_left: SE3,
    baseline: float,
    *,
    image_noise: float = 0.0,
    rng: np.random.Generator | int = 0,
    groups: Sequence[int] = VISIBLE_GROUPS,
) -> StereoPair:
    """A rectified stereo pair: the right camera is ``baseline`` m along the left camera's +x,
    same orientation and intrinsics. ``image_noise`` : std of Gaussian noise added to each
    colour value (0-255 scale), drawn from ``rng``; 0 for none.
    """
    if not (is_number(baseline) and np.isfinite(baseline) and baseline > 0):
        raise ConfigError(f"stereo baseline={baseline!r}; expected a positive distance in m")
    if not (is_number(image_noise) and np.isfinite(image_noise) and image_noise >= 0):
        raise ConfigError(f"stereo image_noise={image_noise!r}; expected >= 0 (grey levels)")
    pose_world_right = pose_world_left @ SE3(pos=(float(baseline), 0.0, 0.0))
    with _offscreen(model, intrinsics) as context:
        left, _ = _draw(model, data, context, intrinsics, pose_world_left, groups)
        right, _ = _draw(model, data, context, intrinsics, pose_world_right, groups)
    if image_noise > 0:
        generator = np.random.default_rng(rng)
        left, right = (
            np.clip(image + generator.normal(0.0, image_noise, image.shape), 0, 255).astype(
                np.uint8
            )
            for image in (left, right)
        )
    return StereoPair(left, right, intrinsics, float(baseline), pose_world_left)


def _add_textures(spec: mujoco.MjSpec, rng: np.random.Generator, texel: float) -> None:
    """A random grey-block texture per geom (object and environment): stereo needs texture.

    Each image is 32 x 32 blocks of uniform random grey (0.15-1.0, so no block is black);
    ``texel`` m is the side of one block on the surface (texuniform: the texture repeats
    1 / (32 texel) times per metre). No specular highlight: it would move between the eyes.
    """
    blocks = _TEXTURE_PIXELS // _TEXTURE_BLOCK
    repeat = 1.0 / (blocks * texel)
    for k, geom in enumerate(spec.geoms):
        grey = rng.uniform(0.15, 1.0, (blocks, blocks))
        image = np.kron(grey, np.ones((_TEXTURE_BLOCK, _TEXTURE_BLOCK)))
        pixels = np.repeat((image * 255).astype(np.uint8)[:, :, None], 3, axis=2)
        texture = spec.add_texture(
            name=f"camera_texture{k}",
            type=mujoco.mjtTexture.mjTEXTURE_2D,
            width=_TEXTURE_PIXELS,
            height=_TEXTURE_PIXELS,
            nchannel=3,
        )
        texture.data = pixels.tobytes()
        material = spec.add_material(name=f"camera_material{k}")
        material.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = texture.name
        material.texrepeat = [repeat, repeat]
        material.texuniform = True
        material.specular = 0.0
        material.shininess = 0.0
        material.rgba = list(geom.rgba)  # the texture tints the geom's own colour
        geom.material = material.name
        geom.rgba = [0.5, 0.5, 0.5, 1.0]  # MuJoCo's default: the material's colour is used


def camera_scene(
    obj: ObjectModel,
    context: Context,
    *,
    textured: bool = True,
    seed: int = 0,
    texel: float = 0.005,
) -> CameraScene:
    """A scene to photograph: ``context``'s elements and ``obj`` at rest where it places it.

    No gripper. ``textured``: a random grey-block texture (seeded by ``seed``, blocks ``texel``
    m wide) on every geom, for the stereo matcher; without it the geoms keep their plain colours.
    """
    if not (is_number(texel) and np.isfinite(texel) and texel > 0):
        raise ConfigError(f"texture texel={texel!r}; expected a positive size in m")
    spec = mujoco.MjSpec()
    spec.modelname = f"camera-{obj.name}-{context.name}"
    # A brighter headlight than MuJoCo's default (ambient 0.1, diffuse 0.4): more contrast for
    # the matcher. It shines along the optical axis, so both eyes see the same shading.
    spec.visual.headlight.ambient = [0.4, 0.4, 0.4]
    spec.visual.headlight.diffuse = [0.6, 0.6, 0.6]
    pose_world_obj = object_pose_in_context(obj, context)
    _add_environment(spec, obj, context, pose_world_obj)
    _add_object(spec, obj, SimOptions().friction)
    if textured:
        _add_textures(spec, np.random.default_rng(seed), texel)
    try:
        model = spec.compile()
    except Exception as exc:  # MuJoCo raises ValueError with its compiler message
        raise SimulationError(
            f"cannot compile the camera scene of object {obj.name!r} in context "
            f"{context.name!r}: {exc}"
        ) from exc
    data = mujoco.MjData(model)
    free = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, "object_free")
    address = int(model.jnt_qposadr[free])
    data.qpos[address : address + 7] = free_joint_qpos(np.asarray(obj.com), pose_world_obj)
    mujoco.mj_forward(model, data)
    return CameraScene(model, data, pose_world_obj)

"""Depth images to point clouds: back-projection through a pinhole camera, and the files.

:func:`depth_to_cloud` turns a depth image (metres along the optical axis) and the camera's
intrinsics into an (n, 3) cloud in the camera frame (OpenCV's: x right, y down, z forward; pixel
(u, v) is column u, row v, centres at integers), or in the world frame given the camera's pose;
pixels with depth 0, NaN or inf are no measurement and are skipped. :func:`read_depth_png` reads
the usual 16-bit PNG in millimetres (0 = no measurement), :func:`write_depth_png` writes one,
:func:`read_intrinsics` reads a JSON file ``{"fx": .., "fy": .., "cx": .., "cy": ..}`` (pixels;
``width`` and ``height`` optional). Not for stereo pairs (:mod:`grasplens.perception.stereo`)
nor for rendering depth (``grasplens.sim.camera``).
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from grasplens._files import size_beyond, write_atomic
from grasplens._numbers import is_number
from grasplens.geometry.se3 import SE3
from grasplens.perception.clouds import PerceptionError

__all__ = [
    "DEPTH_PNG_SCALE",
    "MAX_PARAMETER_JSON_BYTES",
    "Intrinsics",
    "depth_to_cloud",
    "read_depth_png",
    "read_intrinsics",
    "write_depth_png",
]

#: m per unit of a 16-bit depth PNG: millimetres, as most RGB-D cameras and datasets store it.
DEPTH_PNG_SCALE = 0.001
_INTRINSIC_KEYS = ("fx", "fy", "cx", "cy")
#: Largest intrinsics or stereo calibration file read (a few numbers: 64 KiB is generous).
MAX_PARAMETER_JSON_BYTES = 64 * 1024


def _positive(value: object, name: str, unit: str) -> float:
    """``value`` as a float when it is a finite number > 0, else a PerceptionError naming it."""
    number = float(value) if is_number(value) else float("nan")
    if not (np.isfinite(number) and number > 0):
        raise PerceptionError(f"{name}={value!r}; expected a positive number ({unit})")
    return number


def _depth_array(depth: object) -> np.ndarray:
    """A caller's depth image as (h, w) float64, or a PerceptionError."""
    try:
        z = np.asarray(depth, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise PerceptionError(
            f"depth image cannot be read as numbers ({exc}); expected (height, width) floats, m"
        ) from exc
    if z.ndim != 2:
        raise PerceptionError(f"depth image of shape {z.shape}; expected (height, width)")
    return z


@dataclass(frozen=True)
class Intrinsics:
    """A pinhole camera's intrinsics, pixels: focal lengths fx, fy > 0, principal point cx, cy.

    width, height : the image size in pixels when known (checked against the image), else None.
    """

    fx: float
    fy: float
    cx: float
    cy: float
    width: int | None = None
    height: int | None = None

    def __post_init__(self) -> None:
        for name in _INTRINSIC_KEYS:
            value = getattr(self, name)
            if not (is_number(value) and np.isfinite(value)):
                raise PerceptionError(
                    f"intrinsics {name}={value!r}; expected a finite number (pixels)"
                )
        for name in ("fx", "fy"):
            if getattr(self, name) <= 0:
                raise PerceptionError(
                    f"intrinsics {name}={getattr(self, name)!r}; expected a positive focal "
                    "length in pixels"
                )
        for name in ("width", "height"):
            value = getattr(self, name)
            if value is not None and (
                isinstance(value, bool) or not isinstance(value, int) or value < 1
            ):
                raise PerceptionError(f"intrinsics {name}={value!r}; expected a positive integer")

    @property
    def matrix(self) -> np.ndarray:
        """(3, 3) float: K = [[fx, 0, cx], [0, fy, cy], [0, 0, 1]]."""
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])


def depth_to_cloud(
    depth: np.ndarray,
    intrinsics: Intrinsics,
    *,
    pose_world_cam: SE3 | None = None,
    max_depth: float | None = None,
) -> np.ndarray:
    """The cloud a depth image sees: (n, 3) float64, m, camera frame (world frame if
    ``pose_world_cam`` is given), in row-major pixel order.

    depth : (h, w) float, m along the optical axis; 0, NaN and inf are skipped, and so are
    depths above ``max_depth`` (m) when given. A pixel (u, v) at depth z is the point
    ((u - cx) z / fx, (v - cy) z / fy, z).
    """
    z = _depth_array(depth)
    if max_depth is not None:
        _positive(max_depth, "max_depth", "m")
    h, w = z.shape
    expected = (intrinsics.height, intrinsics.width)
    if None not in expected and expected != (h, w):
        raise PerceptionError(
            f"depth image is {w} x {h} pixels but the intrinsics are for {expected[1]} x "
            f"{expected[0]}; pass the intrinsics of this camera and resolution"
        )
    valid = np.isfinite(z) & (z > 0)
    if max_depth is not None:
        valid &= z <= max_depth
    v, u = np.nonzero(valid)
    zs = z[v, u]
    points = np.column_stack(
        [(u - intrinsics.cx) * zs / intrinsics.fx, (v - intrinsics.cy) * zs / intrinsics.fy, zs]
    )
    if pose_world_cam is not None and len(points):
        points = pose_world_cam.apply(points)
    return points.reshape(-1, 3)


def read_depth_png(path: str | os.PathLike[str], *, scale: float = DEPTH_PNG_SCALE) -> np.ndarray:
    """A 16-bit single-channel PNG as depth: (h, w) float32, m (value x ``scale``; 0 stays 0).

    Read with ``cv2.IMREAD_UNCHANGED`` so the 16 bits are kept (a plain read would make 8-bit
    colour of them).
    """
    file = Path(path)
    _positive(scale, "depth PNG scale", "m per unit, e.g. 0.001 for millimetres")
    if not file.is_file():
        raise PerceptionError(f"depth image {str(file)!r} does not exist; expected a 16-bit PNG")
    image = cv2.imread(str(file), cv2.IMREAD_UNCHANGED)
    if image is None:
        raise PerceptionError(
            f"depth image {str(file)!r} cannot be read as an image; expected a PNG"
        )
    if image.dtype != np.uint16 or image.ndim != 2:
        channels = 1 if image.ndim == 2 else image.shape[2]
        raise PerceptionError(
            f"depth image {str(file)!r} is {image.dtype} with {channels} channel(s); expected "
            "16-bit single-channel depth in millimetres (save it as uint16)"
        )
    return (image.astype(np.float32) * np.float32(scale)).astype(np.float32)


def write_depth_png(
    path: str | os.PathLike[str], depth: np.ndarray, *, scale: float = DEPTH_PNG_SCALE
) -> None:
    """Write depth (h, w) float, m, as a 16-bit PNG of depth / ``scale`` (mm by default).

    0, NaN and inf become 0 (no measurement); depths beyond 65535 x ``scale`` are refused.
    """
    z = _depth_array(depth)
    _positive(scale, "depth PNG scale", "m per unit, e.g. 0.001 for millimetres")
    if z.size == 0:
        raise PerceptionError(f"depth image of shape {z.shape} has no pixels; expected h, w >= 1")
    units = np.where(np.isfinite(z) & (z > 0), np.round(z / scale), 0.0)
    if units.max(initial=0.0) > np.iinfo(np.uint16).max:
        raise PerceptionError(
            f"depth {z[np.isfinite(z)].max():.3f} m does not fit a 16-bit PNG at {scale} m per "
            f"unit (at most {np.iinfo(np.uint16).max * scale:.3f} m); pass a larger scale"
        )
    ok, encoded = cv2.imencode(".png", units.astype(np.uint16))
    assert ok  # a non-empty uint16 image always encodes
    try:
        write_atomic(Path(path), encoded.tobytes())
    except OSError as exc:
        raise PerceptionError(
            f"depth image {str(path)!r} cannot be written: {exc.strerror or exc}; expected a "
            "writable path in an existing folder"
        ) from exc


def _read_json_object(
    file: Path, what: str, required: tuple[str, ...], optional: tuple[str, ...], example: str
) -> dict:
    """The JSON object in ``file`` with every ``required`` key and no key outside ``required``
    and ``optional``; a PerceptionError names ``what`` and the file otherwise."""
    expected = ", ".join(required) + (f" and optionally {', '.join(optional)}" if optional else "")
    size = size_beyond(file, MAX_PARAMETER_JSON_BYTES)
    if size is not None:  # a handful of numbers: refused unread
        raise PerceptionError(
            f"{what} {str(file)!r} is {size:,} bytes; expected a small JSON object like "
            f"{example} (at most {MAX_PARAMETER_JSON_BYTES:,} bytes, MAX_PARAMETER_JSON_BYTES)"
        )
    if file.is_dir():
        raise PerceptionError(f"{what} {str(file)!r} is a folder; expected a JSON file")
    try:
        data = json.loads(file.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise PerceptionError(
            f"{what} {str(file)!r} does not exist; expected JSON with {', '.join(required)}"
        ) from None
    except (OSError, UnicodeDecodeError, ValueError, RecursionError) as exc:
        reason = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise PerceptionError(f"{what} {str(file)!r} is not readable JSON: {reason}") from exc
    if not isinstance(data, dict):
        raise PerceptionError(
            f"{what} {str(file)!r} holds a {type(data).__name__}; expected an object like {example}"
        )
    missing = [k for k in required if k not in data]
    if missing:
        raise PerceptionError(
            f"{what} {str(file)!r} lacks {', '.join(missing)}; expected keys {expected}"
        )
    unknown = sorted(set(data) - set(required) - set(optional))
    if unknown:
        raise PerceptionError(
            f"{what} {str(file)!r} has unknown keys {', '.join(unknown)}; expected keys {expected}"
        )
    return data


def read_intrinsics(path: str | os.PathLike[str]) -> Intrinsics:
    """Intrinsics from a JSON object with fx, fy, cx, cy (pixels) and optional width, height."""
    file = Path(path)
    data = _read_json_object(
        file,
        "intrinsics file",
        _INTRINSIC_KEYS,
        ("width", "height"),
        '{"fx": 525, "fy": 525, "cx": 319.5, "cy": 239.5}',
    )
    try:
        return Intrinsics(**data)
    except PerceptionError as exc:
        raise PerceptionError(f"intrinsics file {str(file)!r}: {exc}") from None

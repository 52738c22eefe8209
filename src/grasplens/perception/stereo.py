"""Rectified stereo pairs to point clouds by semi-global matching (the paper's [1], Hirschmüller).

:func:`disparity_sgbm` matches a rectified pair with OpenCV's ``StereoSGBM`` (Hirschmüller's
semi-global matching: a per-pixel matching cost aggregated along several 1-D paths with a small
penalty P1 for disparity changes of one pixel and a large one P2 for larger jumps), giving the
disparity of every left-image pixel in pixels (NaN where no match is trusted);
:func:`disparity_to_depth` turns it into depth z = fx · baseline / disparity and
:func:`stereo_to_cloud` into an (n, 3) cloud in the left camera's frame (OpenCV's: x right, y
down, z forward) through :func:`grasplens.perception.depth.depth_to_cloud`. The calibration of a
rectified pair is fx (= fy, pixels), cx, cy (pixels) and the baseline (m, the right camera's
offset along the left one's +x): :class:`StereoCalibration`, read from JSON by
:func:`read_stereo_calibration`. Not for rectifying raw pairs (use OpenCV's ``stereoRectify``).
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from grasplens._numbers import is_number
from grasplens.geometry.se3 import SE3
from grasplens.perception.clouds import PerceptionError
from grasplens.perception.depth import Intrinsics, _read_json_object, depth_to_cloud

__all__ = [
    "SGBM_MODES",
    "SGBMParams",
    "StereoCalibration",
    "disparity_sgbm",
    "disparity_to_depth",
    "read_stereo_calibration",
    "read_stereo_pair",
    "stereo_to_cloud",
]

#: ``SGBMParams.mode`` -> OpenCV's mode: 5 paths ("sgbm"), 8 paths ("hh", Hirschmüller's full
#: algorithm, slower) or OpenCV's 3-way variant ("3way", fastest).
SGBM_MODES = {
    "sgbm": cv2.STEREO_SGBM_MODE_SGBM,
    "hh": cv2.STEREO_SGBM_MODE_HH,
    "3way": cv2.STEREO_SGBM_MODE_SGBM_3WAY,
}
_CALIBRATION_KEYS = ("fx", "cx", "cy", "baseline")


@dataclass(frozen=True)
class SGBMParams:
    """Settings of OpenCV's semi-global matcher (pixels unless said otherwise).

    min_disparity : smallest disparity searched (0: points at infinity and nearer).
    num_disparities : how many disparities are searched, a positive multiple of 16; the largest
        is min_disparity + num_disparities - 1, so the nearest depth seen is fx · baseline /
        that. The left-most num_disparities columns cannot be matched.
    block_size : odd side of the matched window (3-11 is usual; larger is smoother).
    p1, p2 : penalties for disparity changes of 1 and of more between neighbours; None gives
        OpenCV's recommended 8 · 3 · block_size² and 32 · 3 · block_size² (3 channels).
    uniqueness_ratio : percent by which the best cost must beat the second best (ambiguous
        matches are dropped).
    speckle_window_size, speckle_range : connected regions of fewer than speckle_window_size
        pixels whose disparity varies by more than speckle_range are dropped (0 turns it off).
    disp12_max_diff : largest left-right consistency difference kept (negative: no check).
    pre_filter_cap : clip of the x-derivative pre-filter.
    mode : a key of :data:`SGBM_MODES`.
    """

    min_disparity: int = 0
    num_disparities: int = 64
    block_size: int = 5
    p1: int | None = None
    p2: int | None = None
    uniqueness_ratio: int = 10
    speckle_window_size: int = 100
    speckle_range: int = 2
    disp12_max_diff: int = 1
    pre_filter_cap: int = 63
    mode: str = "sgbm"

    def __post_init__(self) -> None:
        for name in (
            "min_disparity",
            "num_disparities",
            "block_size",
            "uniqueness_ratio",
            "speckle_window_size",
            "speckle_range",
            "disp12_max_diff",
            "pre_filter_cap",
        ):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int | np.integer):
                raise PerceptionError(f"SGBM {name}={value!r}; expected an integer")
        for name in ("p1", "p2"):
            value = getattr(self, name)
            if value is not None and (
                isinstance(value, bool) or not isinstance(value, int | np.integer)
            ):
                raise PerceptionError(f"SGBM {name}={value!r}; expected an integer or None")
        if self.num_disparities < 16 or self.num_disparities % 16:
            raise PerceptionError(
                f"SGBM num_disparities={self.num_disparities!r}; expected a positive multiple of 16"
            )
        if self.block_size < 1 or self.block_size % 2 == 0:
            raise PerceptionError(
                f"SGBM block_size={self.block_size!r}; expected an odd number >= 1"
            )
        if self.mode not in SGBM_MODES:
            raise PerceptionError(
                f"SGBM mode={self.mode!r}; expected one of {', '.join(sorted(SGBM_MODES))}"
            )
        p1, p2 = self.penalties
        if not 0 <= p1 < p2:
            raise PerceptionError(f"SGBM penalties p1={p1}, p2={p2}; expected 0 <= p1 < p2")

    @property
    def penalties(self) -> tuple[int, int]:
        """(P1, P2), the given ones or OpenCV's recommended values for 3 channels."""
        area = 3 * self.block_size**2
        return (
            8 * area if self.p1 is None else self.p1,
            32 * area if self.p2 is None else self.p2,
        )


@dataclass(frozen=True)
class StereoCalibration:
    """A rectified pair's calibration: fx (pixels; fy = fx unless given), cx, cy (pixels),
    baseline (m, the right camera's offset along the left camera's +x)."""

    fx: float
    cx: float
    cy: float
    baseline: float
    fy: float | None = None

    def __post_init__(self) -> None:
        if not (is_number(self.baseline) and np.isfinite(self.baseline) and self.baseline > 0):
            raise PerceptionError(
                f"stereo baseline={self.baseline!r}; expected a positive distance in m"
            )
        self.intrinsics  # noqa: B018 -- validates fx, fy, cx, cy with Intrinsics' messages

    @property
    def intrinsics(self) -> Intrinsics:
        """The left (and right) camera's intrinsics."""
        return Intrinsics(self.fx, self.fx if self.fy is None else self.fy, self.cx, self.cy)


def read_stereo_calibration(path: str | os.PathLike[str]) -> StereoCalibration:
    """A calibration from a JSON object with fx, cx, cy (pixels), baseline (m), optional fy."""
    file = Path(path)
    data = _read_json_object(
        file,
        "stereo calibration",
        _CALIBRATION_KEYS,
        ("fy",),
        '{"fx": 500, "cx": 319.5, "cy": 239.5, "baseline": 0.068}',
    )
    try:
        return StereoCalibration(**data)
    except PerceptionError as exc:
        raise PerceptionError(f"stereo calibration {str(file)!r}: {exc}") from None


def read_stereo_pair(
    left_path: str | os.PathLike[str], right_path: str | os.PathLike[str]
) -> tuple[np.ndarray, np.ndarray]:
    """Two images of one size: ((h, w, 3) uint8, (h, w, 3) uint8), BGR as OpenCV reads them."""
    images = []
    for path in (left_path, right_path):
        # Checked first: OpenCV prints its own warning for a missing file.
        image = cv2.imread(str(path), cv2.IMREAD_COLOR) if Path(path).is_file() else None
        if image is None:
            raise PerceptionError(
                f"stereo image {str(path)!r} does not exist or is not an image; expected a PNG "
                "or JPEG"
            )
        images.append(image)
    if images[0].shape != images[1].shape:
        raise PerceptionError(
            f"stereo images {str(left_path)!r} and {str(right_path)!r} differ in size "
            f"({images[0].shape[1]} x {images[0].shape[0]} and {images[1].shape[1]} x "
            f"{images[1].shape[0]}); expected a rectified pair of one size"
        )
    return images[0], images[1]


def _check_pair(left: np.ndarray, right: np.ndarray, params: SGBMParams) -> None:
    for name, image in (("left", left), ("right", right)):
        if not isinstance(image, np.ndarray):
            raise PerceptionError(
                f"{name} stereo image is a {type(image).__name__}; expected a numpy uint8 "
                "(h, w) grey or (h, w, 3) colour image"
            )
        if image.dtype != np.uint8 or image.ndim not in (2, 3) or image.shape[2:] not in ((), (3,)):
            raise PerceptionError(
                f"{name} stereo image is {image.dtype} of shape {image.shape}; expected uint8 "
                "(h, w) grey or (h, w, 3) colour"
            )
    if left.shape != right.shape:
        raise PerceptionError(
            f"stereo images differ in shape ({left.shape} and {right.shape}); expected a "
            "rectified pair of one size"
        )
    # OpenCV refuses (with its own assertion) images too narrow for the disparity search plus
    # half the window: the matcher needs at least one column it can match.
    width = left.shape[1]
    needed = params.min_disparity + params.num_disparities + params.block_size // 2 + 1
    if width < needed:
        raise PerceptionError(
            f"stereo images are {width} pixels wide; SGBM with min_disparity="
            f"{params.min_disparity}, num_disparities={params.num_disparities} and block_size="
            f"{params.block_size} needs at least {needed}: pass wider images or a smaller "
            "num_disparities (SGBMParams)"
        )


def disparity_sgbm(
    left: np.ndarray, right: np.ndarray, params: SGBMParams = SGBMParams()
) -> np.ndarray:
    """The disparity of each left-image pixel: (h, w) float32, pixels, NaN where none is trusted.

    left, right : (h, w) or (h, w, 3) uint8, a rectified pair (rows aligned; a point at column
    u in the left image is at u - disparity in the right one).
    """
    _check_pair(left, right, params)
    p1, p2 = params.penalties
    matcher = cv2.StereoSGBM.create(
        minDisparity=params.min_disparity,
        numDisparities=params.num_disparities,
        blockSize=params.block_size,
        P1=p1,
        P2=p2,
        disp12MaxDiff=params.disp12_max_diff,
        preFilterCap=params.pre_filter_cap,
        uniquenessRatio=params.uniqueness_ratio,
        speckleWindowSize=params.speckle_window_size,
        speckleRange=params.speckle_range,
        mode=SGBM_MODES[params.mode],
    )
    raw = matcher.compute(np.ascontiguousarray(left), np.ascontiguousarray(right))
    disparity = raw.astype(np.float32) / 16.0  # OpenCV's fixed point: 4 fractional bits
    # Unmatched pixels are (min_disparity - 1) · 16; a disparity <= 0 has no finite depth.
    disparity[(raw < params.min_disparity * 16) | (disparity <= 0)] = np.nan
    return disparity


def disparity_to_depth(disparity: np.ndarray, fx: float, baseline: float) -> np.ndarray:
    """Depth z = fx · baseline / disparity: (h, w) float32, m; 0 where the disparity is NaN or
    not positive. disparity : (h, w) float, pixels. fx : pixels. baseline : m."""
    for name, value in (("fx", fx), ("baseline", baseline)):
        if not (is_number(value) and np.isfinite(value) and value > 0):
            raise PerceptionError(
                f"disparity_to_depth {name}={value!r}; expected a positive number "
                "(fx in pixels, baseline in m)"
            )
    d = np.asarray(disparity, dtype=np.float64)
    valid = np.isfinite(d) & (d > 0)
    depth = np.zeros(d.shape, dtype=np.float64)
    depth[valid] = fx * baseline / d[valid]
    return depth.astype(np.float32)


def stereo_to_cloud(
    left: np.ndarray,
    right: np.ndarray,
    calibration: StereoCalibration,
    params: SGBMParams = SGBMParams(),
    *,
    pose_world_cam: SE3 | None = None,
    max_depth: float | None = None,
) -> np.ndarray:
    """The cloud of a rectified pair: (n, 3) float64, m, left camera frame (world frame given
    the left camera's pose ``pose_world_cam``); unmatched pixels and depths beyond ``max_depth``
    (m) dropped."""
    depth = disparity_to_depth(
        disparity_sgbm(left, right, params), calibration.fx, calibration.baseline
    )
    return depth_to_cloud(
        depth, calibration.intrinsics, pose_world_cam=pose_world_cam, max_depth=max_depth
    )

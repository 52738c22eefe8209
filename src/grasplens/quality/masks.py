"""An object's outline and centre of mass from a mask image (the object is its non-zero pixels).

:func:`read_mask` reads a mask file into an (h, w) bool array; :func:`mask_geometry` gives its
largest external contour and the centroid of its pixels, both in OpenCV pixel coordinates
(x to the right, y down, pixel centres at integers). OpenCV is imported on use. Not for
segmenting photos (the mask is given) nor for contour polygons written in an annotation file.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from grasplens.errors import AnnotationError
from grasplens.quality._optional import require

__all__ = ["mask_geometry", "read_mask"]


def read_mask(path: str | Path) -> np.ndarray:
    """Read a mask image as an (h, w) bool array, True on the object's (non-zero) pixels.

    A colour image counts a pixel as object when any channel is non-zero.

    Raises
    ------
    AnnotationError
        The file is missing or OpenCV cannot decode it.
    """
    cv2 = require("cv2", "opencv-python-headless")
    path = Path(path)
    if not path.is_file():
        raise AnnotationError(f"mask file not found: '{path}'")
    try:
        data = np.fromfile(path, dtype=np.uint8)  # imdecode also copes with non-ASCII paths
    except OSError as exc:
        raise AnnotationError(f"cannot read mask file '{path}': {exc}") from exc
    img = cv2.imdecode(data, cv2.IMREAD_UNCHANGED) if data.size else None
    if img is None:
        raise AnnotationError(f"cannot decode mask image '{path}'; expected a PNG/JPEG/... image")
    return img != 0 if img.ndim == 2 else (img != 0).any(axis=2)


def mask_geometry(mask: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Contour and centroid of a mask.

    mask : (h, w) array, the object is its non-zero pixels ((h, w, c): any channel non-zero).

    Returns (contour, com): contour (k, 2) float px, the largest external contour by area
    (``cv2.findContours``, ``RETR_EXTERNAL``, ``CHAIN_APPROX_SIMPLE``: the boundary pixel
    centres, straight runs compressed to their ends); com (2,) float px, the centroid of all
    non-zero pixels (``cv2.moments``), ``[x, y]``.

    Raises
    ------
    AnnotationError
        The mask is not 2D/3D or has no non-zero pixel.
    """
    cv2 = require("cv2", "opencv-python-headless")
    arr = np.asarray(mask)
    if arr.ndim == 3:
        arr = (arr != 0).any(axis=2)
    if arr.ndim != 2:
        raise AnnotationError(f"mask must be an (h, w) image; got shape {arr.shape}")
    binary = (arr != 0).astype(np.uint8)
    if not binary.any():
        raise AnnotationError(f"mask {binary.shape} has no non-zero pixel; expected the object")
    contours, _ = cv2.findContours(binary, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
    largest = max(contours, key=lambda c: (cv2.contourArea(c), len(c)))
    m = cv2.moments(binary, binaryImage=True)
    com = np.array([m["m10"] / m["m00"], m["m01"] / m["m00"]])
    return largest.reshape(-1, 2).astype(float), com

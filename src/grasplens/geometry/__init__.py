"""Rigid-body geometry shared by every subpackage: SE3 poses and rotation sampling."""

from grasplens.geometry.se3 import (
    SE3,
    matrix_to_quat,
    quat_canonical,
    quat_multiply,
    quat_to_matrix,
    random_quaternion,
)

__all__ = [
    "SE3",
    "matrix_to_quat",
    "quat_canonical",
    "quat_multiply",
    "quat_to_matrix",
    "random_quaternion",
]

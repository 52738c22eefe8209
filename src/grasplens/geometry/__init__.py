"""Rigid-body geometry shared by every subpackage: SE3 poses and rotation sampling.

Every name is imported from its module on first use (``_EXPORTS``; see
:mod:`grasplens`), so importing the package loads none of them.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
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

#: Where each lazily imported name of ``__all__`` is defined.
_EXPORTS: dict[str, str] = {
    "SE3": "grasplens.geometry.se3",
    "matrix_to_quat": "grasplens.geometry.se3",
    "quat_canonical": "grasplens.geometry.se3",
    "quat_multiply": "grasplens.geometry.se3",
    "quat_to_matrix": "grasplens.geometry.se3",
    "random_quaternion": "grasplens.geometry.se3",
}

if not TYPE_CHECKING:  # type checkers see the imports above, not a catch-all __getattr__

    def __getattr__(name: str) -> object:
        from grasplens import _lazy_attribute

        return _lazy_attribute(__name__, _EXPORTS, name)

    def __dir__() -> list[str]:
        return sorted({*globals(), *__all__})

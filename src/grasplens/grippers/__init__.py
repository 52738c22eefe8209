"""Gripper models: the ``Gripper`` interface, the built-in grippers and user MJCF/URDF models.

The built-ins are imported with the package (:data:`GRIPPERS` holds them); the MJCF/URDF
adapter (:mod:`grasplens.grippers.mjcf`) is imported on first use of its names (``_EXPORTS``,
see :mod:`grasplens`) or of a model path in :func:`get_gripper`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, TypeAlias

from grasplens.errors import GripperError
from grasplens.grippers.base import Gripper, GripperBuild
from grasplens.grippers.parallel_jaw import PG70, ParallelJaw
from grasplens.grippers.soft_hand import SOFT_HAND, SoftHand
from grasplens.grippers.three_finger import SDH2, ThreeFinger

if TYPE_CHECKING:
    from grasplens.grippers.mjcf import MjcfGripper, load_mjcf_gripper

__all__ = [
    "GRIPPERS",
    "PG70",
    "SDH2",
    "SOFT_HAND",
    "Gripper",
    "GripperBuild",
    "MjcfGripper",
    "ParallelJaw",
    "SoftHand",
    "ThreeFinger",
    "get_gripper",
    "load_mjcf_gripper",
]

#: Where each lazily imported name of ``__all__`` is defined.
_EXPORTS: dict[str, str] = {
    "MjcfGripper": "grasplens.grippers.mjcf",
    "load_mjcf_gripper": "grasplens.grippers.mjcf",
}

if not TYPE_CHECKING:  # type checkers see the imports above, not a catch-all __getattr__

    def __getattr__(name: str) -> object:
        from grasplens import _lazy_attribute

        return _lazy_attribute(__name__, _EXPORTS, name)

    def __dir__() -> list[str]:
        return sorted({*globals(), *__all__})


# The built-ins are frozen dataclasses, so get_gripper can list their fields and replace them.
BuiltinGripper: TypeAlias = ParallelJaw | ThreeFinger | SoftHand

GRIPPERS: dict[str, BuiltinGripper] = {"parallel_jaw": PG70, "sdh": SDH2, "soft_hand": SOFT_HAND}


def get_gripper(name: str, **overrides: Any) -> Gripper:
    """A built-in gripper by name, or a user's MJCF/URDF model by file path (.xml, .mjcf or
    .urdf, with its TOML adapter beside it), with parameters replaced by ``overrides``."""
    import dataclasses

    if name not in GRIPPERS:  # a built-in's name is never a model path: no adapter to load
        from grasplens.grippers.mjcf import gripper_from_path, is_model_path

        if is_model_path(name):
            return gripper_from_path(name, **overrides)
        raise GripperError(
            f"unknown gripper {name!r}; expected one of {', '.join(GRIPPERS)} "
            "or a path to an MJCF/URDF model with a TOML adapter"
        )
    base = GRIPPERS[name]
    fields = [f.name for f in dataclasses.fields(base) if f.name != "name"]
    unknown = sorted(set(overrides) - set(fields))
    if unknown:
        raise GripperError(
            f"gripper {name!r} has no parameter {', '.join(map(repr, unknown))}; expected some "
            f"of {', '.join(fields)}"
        )
    try:
        return dataclasses.replace(base, **overrides) if overrides else base
    except TypeError as exc:  # a value the parameter checks cannot compare (a string, None)
        raise GripperError(
            f"gripper {name!r}: a value in {overrides!r} has the wrong type; expected numbers "
            "(tuples of numbers for sizes)"
        ) from exc

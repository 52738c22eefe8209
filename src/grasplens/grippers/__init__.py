"""Gripper models: the ``Gripper`` interface and the built-in grippers."""

from grasplens.errors import GripperError
from grasplens.grippers.base import Gripper, GripperBuild
from grasplens.grippers.parallel_jaw import PG70, ParallelJaw

__all__ = ["GRIPPERS", "Gripper", "GripperBuild", "ParallelJaw", "PG70", "get_gripper"]

GRIPPERS: dict[str, Gripper] = {"parallel_jaw": PG70}


def get_gripper(name: str, **overrides: float) -> Gripper:
    """A built-in gripper by name, with parameters replaced by ``overrides``."""
    import dataclasses

    if name not in GRIPPERS:
        raise GripperError(f"unknown gripper {name!r}; expected one of {', '.join(GRIPPERS)}")
    base = GRIPPERS[name]
    return dataclasses.replace(base, **overrides) if overrides else base

"""grasplens: how likely a grasp is to hold, why, and whether it transfers between contexts."""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("grasplens")
except PackageNotFoundError:  # running from a source tree without installation
    __version__ = "0.0.0"

__all__ = ["__version__"]

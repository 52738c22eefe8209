"""grasplens: how likely a grasp is to hold, why, and whether it transfers between contexts."""

import os
from importlib.metadata import PackageNotFoundError, version

# MuJoCo picks its OpenGL backend when it is first imported; headless machines need EGL for the
# bottom-view pictures (a user's own MUJOCO_GL wins; without GL the pictures fall back to a
# drawing).
os.environ.setdefault("MUJOCO_GL", "egl")

try:
    __version__ = version("grasplens")
except PackageNotFoundError:  # running from a source tree without installation
    __version__ = "0.0.0"

__all__ = ["__version__"]

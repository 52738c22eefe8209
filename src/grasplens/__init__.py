"""grasplens: how likely a grasp is to hold, why, and whether it transfers between contexts.

Importing grasplens, or any of its packages, loads nothing heavy. Each package names its public
objects in one table (``_EXPORTS``: name -> defining module) and imports a module the first
time one of its names is used, through a module ``__getattr__`` (PEP 562) that calls
:func:`_lazy_attribute`; the ``TYPE_CHECKING`` imports beside the table tell type checkers the
same names. Heavy optional libraries (trimesh, pandas, scikit-learn, matplotlib, torch, Ray)
are imported inside the functions that use them, so a run on a built-in object never loads
them (tests/test_startup.py; README, Performance).
"""

from __future__ import annotations

import importlib
import os
import sys

TYPE_CHECKING = False  # typing.TYPE_CHECKING, without importing typing (mypy knows the name)
if TYPE_CHECKING:
    from collections.abc import Mapping

    __version__: str

# MuJoCo picks its OpenGL backend when it is first imported; headless machines need EGL for the
# bottom-view pictures (a user's own MUJOCO_GL wins; without GL the pictures fall back to a
# drawing).
os.environ.setdefault("MUJOCO_GL", "egl")

__all__ = ["__version__"]


def _lazy_attribute(package: str, exports: Mapping[str, str], name: str) -> object:
    """Attribute ``name`` of ``package``, imported from the module ``exports[name]`` and kept in
    the package, so each name is imported once (a package's ``__getattr__`` calls this).

    Raises AttributeError for a name ``exports`` does not hold, as a module without it would.
    """
    if name not in exports:
        raise AttributeError(f"module {package!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(exports[name]), name)
    setattr(sys.modules[package], name, value)
    return value


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("grasplens")
    except PackageNotFoundError:  # running from a source tree without installation
        return "0.0.0"


if not TYPE_CHECKING:  # type checkers see the declaration above, not a catch-all __getattr__

    def __getattr__(name: str) -> object:
        # __version__ on first use: importlib.metadata alone takes longer to load than the rest
        if name == "__version__":
            globals()[name] = value = _version()
            return value
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")

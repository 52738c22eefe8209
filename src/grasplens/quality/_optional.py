"""Importing the optional packages of image annotations, with an error that says what to install.

jsonschema (validating annotation files) and OpenCV (reading masks) are imported only when an
annotation feature is used, so grasplens installs and simulates without them. Not for packages
every install has, nor for the simulation backends (Ray has its own message).
"""

from __future__ import annotations

import importlib
from typing import Any

from grasplens.errors import AnnotationError

__all__ = ["require"]


def require(module: str, pip_name: str) -> Any:
    """The imported ``module``; :class:`AnnotationError` naming ``pip_name`` if it is missing."""
    try:
        return importlib.import_module(module)
    except ImportError as exc:
        raise AnnotationError(
            f"image annotations need {module!r}, which is not installed; `pip install {pip_name}`"
        ) from exc

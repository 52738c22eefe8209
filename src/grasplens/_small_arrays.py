"""NumPy reductions on arrays of a few numbers, without the Python wrappers around them.

A simulation trial and the visual metrics of every grasp reduce arrays of a few elements many
times; ``ndarray.any()``, ``.all()``, ``.max()`` and ``np.linalg.norm`` spend more time in their
argument handling than in the reduction. These give the same results, bit for bit. Not for
large arrays, where the wrappers cost nothing.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

__all__ = ["all_", "any_", "largest", "max_", "norm"]

any_ = np.logical_or.reduce
all_ = np.logical_and.reduce
max_ = np.maximum.reduce


def largest(x: np.ndarray) -> Any:
    """x.max() of an array without signed zeros (|qvel|, integer codes), NaN if x has one, at a
    third of its cost for a few numbers: argmax is a plain C method (it also picks the first
    NaN), max a ufunc reduction behind a Python wrapper. A NumPy scalar of x's dtype."""
    return x[x.argmax()]


def norm(x: np.ndarray) -> float:
    """np.linalg.norm of a 1-D float array with the same bits: it is sqrt(x.dot(x)) there too,
    behind a few microseconds of argument handling."""
    return math.sqrt(x.dot(x))

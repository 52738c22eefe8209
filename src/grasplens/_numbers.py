"""Is a value a number? The one check every boundary that reads user settings uses.

A setting from a TOML file, a JSON document or a Python caller is a number when it is an int or
float (or a NumPy integer or floating scalar), never a bool (``True`` is an ``int`` in Python,
and a setting of ``true`` is a mistake, not 1).
"""

from __future__ import annotations

import math
from typing import Any, TypeGuard

import numpy as np

__all__ = ["is_finite_number", "is_number"]


def is_number(value: object) -> TypeGuard[int | float | np.integer[Any] | np.floating[Any]]:
    """True for an int, float or NumPy real scalar that is not a bool (NaN and inf included)."""
    return isinstance(value, int | float | np.integer | np.floating) and not isinstance(
        value, bool | np.bool_
    )


def is_finite_number(value: object) -> TypeGuard[int | float | np.integer[Any] | np.floating[Any]]:
    """:func:`is_number` and finite (an integer beyond the float range is not)."""
    if not is_number(value):
        return False
    try:
        return math.isfinite(float(value))
    except OverflowError:
        return False

"""Is a value a number? The one check every boundary that reads user settings uses, and the one
spelling of a value that is not defined.

A setting from a TOML file, a JSON document or a Python caller is a number when it is an int or
float (or a NumPy integer or floating scalar), never a bool (``True`` is an ``int`` in Python,
and a setting of ``true`` is a mistake, not 1).
"""

from __future__ import annotations

import math
import sys
from typing import TYPE_CHECKING, Any, TypeGuard

if TYPE_CHECKING:
    import numpy as np

__all__ = ["UNDEFINED", "is_finite_number", "is_number"]

#: How every text table and CLI line prints a value that is not defined (an MCC whose
#: confusion matrix has an empty row, a success rate of no trials): one spelling everywhere.
#: JSON writes null and CSV an empty field instead.
UNDEFINED = "n/a"


def is_number(value: object) -> TypeGuard[int | float | np.integer[Any] | np.floating[Any]]:
    """True for an int, float or NumPy real scalar that is not a bool (NaN and inf included)."""
    if isinstance(value, bool):
        return False
    if isinstance(value, int | float):
        return True
    # A NumPy scalar exists only once NumPy is imported: this module does not import it, so
    # that UNDEFINED and these checks cost `grasplens --help` nothing.
    numpy = sys.modules.get("numpy")
    return numpy is not None and isinstance(value, numpy.integer | numpy.floating)


def is_finite_number(value: object) -> TypeGuard[int | float | np.integer[Any] | np.floating[Any]]:
    """:func:`is_number` and finite (an integer beyond the float range is not)."""
    if not is_number(value):
        return False
    try:
        return math.isfinite(float(value))
    except OverflowError:
        return False

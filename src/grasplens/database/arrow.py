"""Arrow arrays and scalars from numpy arrays and Python values, without loading pandas.

pyarrow converts a Python or numpy value (``pa.array``, ``pa.scalar``, a compute function given
a Python number) only after asking whether it is a pandas object, and asking imports pandas:
about a third of a second that a simulation run, which never sees pandas, would pay on its
first write. These functions build the same arrays from their buffers (``Array.from_buffers``),
which asks nothing: the values, types and nulls are those ``pa.array`` gives. The writing path
(:mod:`grasplens.sim.batch`, :mod:`grasplens.database.schema`,
:mod:`grasplens.database.writer`) uses them; readers, which hand tables to pandas anyway, need
not. Nested and temporal types are left to ``pa.array`` (:func:`array`).
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np
import pyarrow as pa

__all__ = ["array", "numbers", "numpy_type", "scalar", "strings"]

#: The numpy dtype of each fixed-width Arrow type these functions build.
_NUMPY: dict[pa.DataType, type[np.generic]] = {
    pa.int16(): np.int16,
    pa.int32(): np.int32,
    pa.int64(): np.int64,
    pa.float32(): np.float32,
    pa.float64(): np.float64,
}


def numpy_type(type: pa.DataType) -> type[np.generic]:
    """The numpy dtype of a fixed-width number type (``type.to_pandas_dtype()``, without
    pandas)."""
    return _NUMPY[type]


def _validity(valid: np.ndarray) -> tuple[pa.Buffer | None, int]:
    """Arrow's validity bitmap of a (n,) bool mask (None when every value is valid), and the
    number of nulls."""
    nulls = int(len(valid) - np.count_nonzero(valid))
    if not nulls:
        return None, 0
    return pa.py_buffer(np.packbits(valid, bitorder="little")), nulls


def numbers(values: Sequence[Any] | np.ndarray, type: pa.DataType) -> pa.Array:
    """``pa.array(values, type=type)`` for a fixed-width number type (int16/32/64, float32/64).

    values : (n,) numbers, numpy or Python; a Python ``None`` is a null (NaN stays NaN).

    Raises
    ------
    OverflowError, TypeError, ValueError
        A value does not fit ``type`` or is not a number, as numpy says.
    """
    dtype = _NUMPY[type]
    if isinstance(values, np.ndarray):
        data, valid = np.ascontiguousarray(values, dtype=dtype), None
    else:
        valid = np.array([v is not None for v in values], dtype=bool)
        data = np.array([0 if v is None else v for v in values], dtype=dtype)
    validity, nulls = _validity(valid) if valid is not None else (None, 0)
    return pa.Array.from_buffers(type, len(data), [validity, pa.py_buffer(data)], nulls)


def strings(values: Iterable[Any]) -> pa.Array:
    """``pa.array(values, type=pa.string())``: UTF-8 strings, ``None`` a null."""
    values = list(values)
    encoded = [b"" if v is None else str(v).encode() for v in values]
    offsets = np.zeros(len(encoded) + 1, dtype=np.int32)
    offsets[1:] = np.cumsum([len(e) for e in encoded])
    validity, nulls = _validity(np.array([v is not None for v in values], dtype=bool))
    buffers = [validity, pa.py_buffer(offsets), pa.py_buffer(b"".join(encoded))]
    return pa.Array.from_buffers(pa.string(), len(encoded), buffers, nulls)


def scalar(value: str | float | bool, type: pa.DataType) -> pa.Scalar:
    """``pa.scalar(value, type=type)`` for a string, number or bool."""
    if pa.types.is_string(type):
        return strings([str(value)])[0]
    if pa.types.is_boolean(type):
        bits = pa.py_buffer(np.packbits(np.array([bool(value)]), bitorder="little"))
        return pa.Array.from_buffers(pa.bool_(), 1, [None, bits])[0]
    return numbers([value], type)[0]


def array(values: Sequence[Any] | np.ndarray, type: pa.DataType) -> pa.Array:
    """``pa.array(values, type=type)``: from buffers for strings and fixed-width numbers, by
    ``pa.array`` itself (which may load pandas) for any other type."""
    if pa.types.is_string(type):
        return strings(values)
    if type in _NUMPY:
        return numbers(values, type)
    return pa.array(values, type=type)

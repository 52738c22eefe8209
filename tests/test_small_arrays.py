"""The cheap reductions give NumPy's own results, bit for bit."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from grasplens._small_arrays import all_, any_, largest, max_, norm

floats = arrays(np.float64, st.integers(1, 12), elements=st.floats(-1e6, 1e6, width=64))


@given(floats)
def test_norm_and_reductions_have_numpys_bits(x):
    assert norm(x) == np.linalg.norm(x)
    assert max_(x) == x.max()
    assert any_(x > 0) == (x > 0).any() and all_(x > 0) == (x > 0).all()
    assert largest(np.abs(x)) == np.abs(x).max()


def test_largest_is_nan_when_an_element_is():
    assert math.isnan(largest(np.array([1.0, np.nan, 3.0])))

"""The one "is this setting a number" check of every boundary (grasplens._numbers)."""

from __future__ import annotations

import numpy as np
import pytest

from grasplens._numbers import is_finite_number, is_number


@pytest.mark.parametrize("value", [0, 3, -2.5, np.float32(1.5), np.int64(7), float("nan"), np.inf])
def test_ints_floats_and_numpy_scalars_are_numbers(value) -> None:
    assert is_number(value)


@pytest.mark.parametrize("value", [True, False, np.bool_(True), "1", None, [1.0], 1j])
def test_bools_strings_and_containers_are_not(value) -> None:
    assert not is_number(value) and not is_finite_number(value)


@pytest.mark.parametrize("value", [float("nan"), float("inf"), -np.inf, 10**400])
def test_non_finite_values_and_huge_integers_are_not_finite_numbers(value) -> None:
    assert not is_finite_number(value)


def test_finite_numbers() -> None:
    assert is_finite_number(2) and is_finite_number(np.float64(-0.5)) and is_finite_number(10**300)

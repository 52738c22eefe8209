"""Most salient feature: standardised, in the direction of the prediction."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from grasplens.errors import ExplainError
from grasplens.explain.salience import (
    HIGHER_IS_BETTER,
    most_salient_feature,
    standardised_deviation,
)

# q1: mean 0, std 1; q2: mean 0, std 2.
X_REF = np.array([[-1.0, -2.0], [1.0, 2.0]])


def test_success_picks_the_feature_most_above_the_mean_after_standardising():
    # Raw deviations favour q2 (1.0 > 0.6), z-scores favour q1 (0.6 > 0.5).
    assert most_salient_feature(np.array([0.6, 1.0]), X_REF, 1, ["q1", "q2"]) == 0


def test_failure_picks_the_feature_most_below_the_mean():
    x = np.array([0.5, -1.6])  # z = (0.5, -0.8)
    assert most_salient_feature(x, X_REF, 0, ["q1", "q2"]) == 1
    assert most_salient_feature(x, X_REF, 1, ["q1", "q2"]) == 0


def test_lower_is_better_feature_flips_direction(monkeypatch):
    # The alternative's sign flips with it: see select_alternative(higher_is_better=False).
    monkeypatch.setitem(HIGHER_IS_BETTER, "cost", False)
    x = np.array([0.5, 1.6])  # z = (0.5, 0.8); a high cost is bad
    assert most_salient_feature(x, X_REF, 1, ["q1", "cost"]) == 0
    assert most_salient_feature(x, X_REF, 0, ["q1", "cost"]) == 1


def test_constant_feature_has_zero_deviation():
    X = np.array([[0.0, 3.0], [1.0, 3.0]])
    np.testing.assert_allclose(standardised_deviation(np.array([1.0, 5.0]), X), [1.0, 0.0])


@settings(max_examples=50, deadline=None)
@given(
    arrays(np.int64, (6, 3), elements=st.integers(-10, 10)), st.integers(0, 5), st.integers(0, 1)
)
def test_choice_ignores_affine_rescaling_of_a_feature(X, q, prediction):
    X = X.astype(float)
    j = most_salient_feature(X[q], X, prediction)
    scaled = X * np.array([1.0, 7.0, 1.0]) + np.array([0.0, -3.0, 0.0])
    z = standardised_deviation(X[q], X)
    direction = 1 if prediction else -1
    if np.sort(direction * z)[-1] - np.sort(direction * z)[-2] > 1e-6:  # no near-tie
        assert most_salient_feature(scaled[q], scaled, prediction) == j


def test_bad_prediction_raises():
    with pytest.raises(ExplainError, match="prediction must be 0"):
        most_salient_feature(np.zeros(2), X_REF, 2)


def test_shape_mismatch_raises():
    with pytest.raises(ExplainError, match=r"\(3,\)"):
        most_salient_feature(np.zeros(3), X_REF, 1)


def test_name_count_mismatch_raises():
    with pytest.raises(ExplainError, match="1 feature names for 2"):
        most_salient_feature(np.zeros(2), X_REF, 1, ["q1"])


def test_non_finite_raises():
    with pytest.raises(ExplainError, match="finite"):
        most_salient_feature(np.array([np.nan, 0.0]), X_REF, 1)

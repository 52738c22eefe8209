"""The metric-sum classifier: G-mean threshold, predictions, calibration, estimator contract."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose, assert_array_equal
from sklearn.base import clone
from sklearn.utils.estimator_checks import parametrize_with_checks

from grasplens.errors import LearnError
from grasplens.learn.threshold import MetricSumClassifier, platt_scaling, platt_slope


def brute_force_threshold(y: np.ndarray, score: np.ndarray) -> tuple[float, float]:
    """Every distinct score as a candidate, highest first; the first maximum wins."""
    best_t, best_g = None, -1.0
    pos, neg = y == 1, y == 0
    for t in np.unique(score)[::-1]:
        predicted = score >= t
        tpr = predicted[pos].sum() / pos.sum()
        fpr = predicted[neg].sum() / neg.sum()
        g = np.sqrt(tpr * (1.0 - fpr))
        if g > best_g:
            best_t, best_g = t, g
    return float(best_t), float(best_g)


@st.composite
def labelled_scores(draw):
    n = draw(st.integers(4, 30))
    # Small integers give many tied scores and tied G-means.
    X = np.array(
        draw(st.lists(st.tuples(st.integers(0, 4), st.integers(0, 4)), min_size=n, max_size=n)),
        dtype=float,
    )
    y = np.array(draw(st.lists(st.integers(0, 1), min_size=n, max_size=n)))
    y[0], y[1] = 0, 1
    return X, y


@settings(max_examples=150, deadline=None)
@given(labelled_scores())
def test_threshold_is_the_brute_force_gmean_maximum_including_ties(data):
    X, y = data
    model = MetricSumClassifier().fit(X, y)
    t, g = brute_force_threshold(y, X.sum(axis=1))
    assert model.threshold_ == t
    assert_allclose(model.gmean_, g, rtol=0, atol=1e-12)
    assert_array_equal(model.predict(X), (X.sum(axis=1) >= t).astype(int))


def test_dataframe_features_are_the_columns_added():
    df = pd.DataFrame(
        {"q1": [0.1, 0.2, 0.8, 0.9], "q2": [0.2, 0.1, 0.9, 0.7], "q3": [9.0, 8.0, 0.0, 1.0]}
    )
    y = np.array([0, 0, 1, 1])
    model = MetricSumClassifier(features=("q1", "q2")).fit(df, y)
    assert model.features_ == ("q1", "q2")
    assert model.n_features_in_ == 2
    assert model.threshold_ == pytest.approx(1.6)  # lowest successful sum: 0.9 + 0.7
    assert model.gmean_ == pytest.approx(1.0)
    assert_array_equal(model.predict(df), y)


def test_probabilities_are_monotone_in_the_score_and_follow_classes():
    rng = np.random.default_rng(3)
    X = rng.random((60, 2))
    y = np.where(X.sum(axis=1) + 0.3 * rng.standard_normal(60) > 1.0, "success", "failure")
    model = MetricSumClassifier().fit(X, y)
    assert list(model.classes_) == ["failure", "success"]
    grid = np.column_stack([np.linspace(0, 2, 50), np.zeros(50)])
    proba = model.predict_proba(grid)
    assert_allclose(proba.sum(axis=1), 1.0, atol=1e-12)
    assert np.all(np.diff(proba[:, 1]) >= 0)
    assert proba[0, 1] < 0.5 < proba[-1, 1]


def test_platt_scaling_stays_finite_on_separable_scores():
    a, b = platt_scaling(np.array([0.0, 0.1, 0.9, 1.0]), np.array([False, False, True, True]))
    assert np.isfinite([a, b]).all() and a > 0
    assert -b / a == pytest.approx(0.5, abs=1e-6)  # symmetric data: crossing halfway


def test_one_class_raises_learn_error():
    with pytest.raises(LearnError, match="two classes"):
        MetricSumClassifier().fit(np.ones((5, 2)), np.ones(5, dtype=int))


def test_missing_feature_column_raises_learn_error():
    df = pd.DataFrame({"q1": [0.1, 0.9]})
    with pytest.raises(LearnError, match="q2"):
        MetricSumClassifier(features=("q1", "q2")).fit(df, [0, 1])


def test_feature_names_must_match_array_columns():
    with pytest.raises(LearnError, match="one name per column"):
        MetricSumClassifier(features=("q1",)).fit(np.ones((4, 2)), [0, 1, 0, 1])


def test_clone_and_params():
    model = MetricSumClassifier(features=("q1", "q2"))
    assert model.get_params() == {"features": ("q1", "q2")}
    copy = clone(model)
    assert copy.get_params() == model.get_params() and copy is not model
    assert copy.set_params(features=None).features is None


@parametrize_with_checks(
    [MetricSumClassifier()],
    expected_failed_checks=lambda est: {
        # The weights are fixed at 1, so a sum of blob coordinates cannot separate the blobs.
        "check_classifiers_train": "unit weights by design",
    },
)
def test_sklearn_estimator_contract(estimator, check):
    check(estimator)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_probability_is_at_least_half_exactly_where_success_is_predicted(seed):
    """The probability shown beside a label agrees with it: P(success) >= 0.5 iff predicted
    success, with the 0.5 crossing at the G-mean threshold (skewed classes, noisy scores)."""
    rng = np.random.default_rng(seed)
    X = rng.random((80, 2))
    y = (X.sum(axis=1) + 0.4 * rng.standard_normal(80) > 1.3).astype(int)  # ~1 : 3
    model = MetricSumClassifier().fit(X, y)
    grid = np.column_stack([np.linspace(-0.5, 2.5, 601), np.zeros(601)])
    test = np.vstack([X, grid, [[model.threshold_, 0.0]]])
    p = model.predict_proba(test)[:, 1]
    assert_array_equal(model.predict(test) == 1, p >= 0.5)
    assert np.all(np.diff(model.predict_proba(grid)[:, 1]) >= 0)
    assert -model.calibration_intercept_ / model.calibration_coef_ == pytest.approx(
        model.threshold_, rel=1e-12
    )


def test_probability_agrees_with_the_label_when_scores_carry_no_signal():
    X = np.array([[0.0], [1.0], [2.0], [3.0]])
    model = MetricSumClassifier().fit(X, [1, 0, 1, 0])  # the score anti-predicts
    p = model.predict_proba(X)[:, 1]
    assert_array_equal(model.predict(X) == 1, p >= 0.5)
    assert model.calibration_coef_ > 0


def test_platt_slope_is_positive_and_fits_separable_scores():
    score = np.array([0.0, 0.1, 0.9, 1.0])
    a = platt_slope(score, score > 0.5, threshold=0.5)
    assert np.isfinite(a) and a > 1.0  # separable: steep, yet finite thanks to Platt's targets

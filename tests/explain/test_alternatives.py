"""The alternative grasp: DESIGN's i* with the distance term subtracted."""

from __future__ import annotations

import numpy as np
import pytest

from grasplens.errors import ExplainError
from grasplens.explain.alternatives import alternative_scores, select_alternative


def test_failure_query_gets_the_closest_better_alternative():
    x_q = np.array([0.2, 0.5])
    X = np.array(
        [
            [0.9, 0.9],  # gain 0.7, distance 0.4 -> 0.3 (argmax without the distance)
            [0.7, 0.5],  # gain 0.5, distance 0.0 -> 0.5  <- i*
            [0.8, 0.1],  # gain 0.6, distance 0.4 -> 0.2
            [1.0, 0.5],  # gain 0.8, distance 0.0 -> 0.8 but the same prediction as the query
        ]
    )
    predictions = np.array([1, 1, 1, 0])
    np.testing.assert_allclose(
        alternative_scores(x_q, X, 0, 0), [0.3, 0.5, 0.2, 0.8], rtol=0, atol=1e-12
    )
    assert select_alternative(x_q, X, predictions, 0, 0) == 1
    # Eq. 5 as printed (distance added) would choose row 0: 1.1 > 1.0 > 0.5.
    gain = X[:, 0] - x_q[0]
    added = np.where(predictions == 1, gain + np.abs(X[:, 1] - x_q[1]), -np.inf)
    assert int(np.argmax(added)) == 0


def test_success_query_gets_the_closest_worse_alternative_with_three_features():
    x_q = np.array([0.5, 0.5, 0.5])
    X = np.array(
        [
            [0.5, 0.1, 0.5],  # gain 0.4, distance 0 -> 0.4  <- i*
            [0.9, 0.0, 0.9],  # gain 0.5, distance √0.32/√2 = 0.4 -> 0.1
            [0.5, 0.3, 0.6],  # gain 0.2, distance 0.1/√2 -> 0.129
        ]
    )
    predictions = np.zeros(3, dtype=int)
    np.testing.assert_allclose(
        alternative_scores(x_q, X, 1, 1), [0.4, 0.1, 0.2 - 0.1 / np.sqrt(2)], atol=1e-12
    )
    assert select_alternative(x_q, X, predictions, 1, 1) == 0
    assert int(np.argmax(-(X[:, 1] - x_q[1]))) == 1  # without the distance: row 1


def test_ties_go_to_the_first_row():
    X = np.array([[0.3, 0.0], [0.3, 0.0]])
    assert select_alternative(np.zeros(2), X, np.array([1, 1]), 0, 0) == 0


def test_one_feature_has_no_distance_term():
    X = np.array([[0.3], [0.9]])
    assert select_alternative(np.array([0.1]), X, np.array([1, 1]), 0, 0) == 1


def test_no_opposite_prediction_raises():
    with pytest.raises(ExplainError, match="no example is predicted success"):
        select_alternative(np.zeros(2), np.ones((3, 2)), np.zeros(3, dtype=int), 0, 0)


def test_bad_feature_index_raises():
    with pytest.raises(ExplainError, match="j=2 out of range"):
        select_alternative(np.zeros(2), np.ones((3, 2)), np.ones(3, dtype=int), 0, 2)


def test_shape_mismatch_raises():
    with pytest.raises(ExplainError, match="predictions"):
        select_alternative(np.zeros(2), np.ones((3, 2)), np.ones(2, dtype=int), 0, 0)


def test_bad_query_prediction_raises():
    with pytest.raises(ExplainError, match="query_prediction"):
        select_alternative(np.zeros(2), np.ones((3, 2)), np.ones(3, dtype=int), 3, 0)


def test_non_finite_raises():
    with pytest.raises(ExplainError, match="finite"):
        select_alternative(np.zeros(2), np.full((3, 2), np.inf), np.ones(3, dtype=int), 0, 0)

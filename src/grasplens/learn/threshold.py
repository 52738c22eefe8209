"""The metric-sum classifier of seed 000: add grasp quality metrics, cut at one threshold.

The score of a grasp is the sum of its metric columns (seed 000 adds Q1, regularity, and Q2,
distance). The threshold is the one on the training ROC curve that maximises the geometric mean
of recall and specificity, √(TPR·(1 − FPR)). Probabilities come from a one-dimensional logistic
fit on the training scores (Platt scaling) centred on that threshold, P(success) =
expit(a·(score − threshold)) with a > 0, so a grasp is predicted to succeed exactly when its
probability is at least 0.5: the label and the probability shown beside it never disagree. Not
a general linear model: every metric has weight 1.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np
import pandas as pd
from scipy.optimize import minimize
from scipy.special import expit, log_expit
from sklearn.base import BaseEstimator, ClassifierMixin
from sklearn.metrics import roc_curve
from sklearn.utils.multiclass import check_classification_targets, type_of_target
from sklearn.utils.validation import check_is_fitted, validate_data

from grasplens.errors import LearnError

if TYPE_CHECKING:
    from numpy.typing import ArrayLike
    from sklearn.utils import Tags

__all__ = ["MetricSumClassifier", "best_gmean_threshold", "platt_scaling", "platt_slope"]

#: The least slope of :func:`platt_slope` per unit of the scores' spread: where the scores carry
#: no signal the probabilities stay a hair on the side of 0.5 that the threshold decides.
_MIN_SLOPE = 1e-6


def best_gmean_threshold(y_true: np.ndarray, score: np.ndarray) -> tuple[float, float]:
    """Threshold on ``score`` maximising √(TPR·(1 − FPR)), and that maximum.

    Parameters
    ----------
    y_true : (n,) bool or {0, 1}
        True for a positive (successful) example.
    score : (n,) float
        Higher means more likely positive; a grasp is predicted positive when
        ``score >= threshold``.

    The candidates are the thresholds of ``roc_curve(..., drop_intermediate=False)``, i.e. every
    distinct score, less the infinite first one (which predicts nothing positive). Among equal
    maxima the first in ROC order, i.e. the highest threshold, wins.
    """
    fpr, tpr, thresholds = roc_curve(y_true, score, drop_intermediate=False)
    fpr, tpr, thresholds = fpr[1:], tpr[1:], thresholds[1:]
    gmean = np.sqrt(tpr * (1.0 - fpr))
    best = int(np.argmax(gmean))
    return float(thresholds[best]), float(gmean[best])


def platt_scaling(score: np.ndarray, positive: np.ndarray) -> tuple[float, float]:
    """Platt's sigmoid ``P(positive | score) = expit(a · score + b)``; returns ``(a, b)``.

    Parameters
    ----------
    score : (n,) float
    positive : (n,) bool

    Platt's smoothed targets, (N₊ + 1)/(N₊ + 2) and 1/(N₋ + 2), keep ``a`` finite on separable
    data, where a plain logistic fit diverges; no other regularisation shrinks the slope.
    """
    positive = np.asarray(positive, dtype=bool)
    n_pos, n_neg = int(positive.sum()), int((~positive).sum())
    target = np.where(positive, (n_pos + 1.0) / (n_pos + 2.0), 1.0 / (n_neg + 2.0))
    # Centre and scale the score so the optimiser sees a well-conditioned problem.
    centre = float(np.mean(score))
    scale = float(np.std(score)) or 1.0
    z = (np.asarray(score, dtype=float) - centre) / scale

    def loss(ab: np.ndarray) -> tuple[float, np.ndarray]:
        f = ab[0] * z + ab[1]
        value = -np.sum(target * log_expit(f) + (1.0 - target) * log_expit(-f))
        residual = expit(f) - target
        return float(value), np.array([np.sum(residual * z), np.sum(residual)])

    a, b = minimize(loss, np.zeros(2), jac=True, method="BFGS").x
    return float(a / scale), float(b - a * centre / scale)


def platt_slope(score: np.ndarray, positive: np.ndarray, threshold: float) -> float:
    """Slope ``a > 0`` of Platt's sigmoid pinned at ``threshold``: ``P = expit(a·(score − t))``.

    Parameters
    ----------
    score : (n,) float
    positive : (n,) bool
    threshold : float
        Where the probability is 0.5 (the classifier's decision threshold).

    Platt's smoothed targets as in :func:`platt_scaling`; the fit is a convex one-parameter
    problem bounded below by a tiny positive slope, so the probability increases with the score
    and is ``>= 0.5`` exactly when ``score >= threshold``, even when the scores carry no signal.
    """
    positive = np.asarray(positive, dtype=bool)
    n_pos, n_neg = int(positive.sum()), int((~positive).sum())
    target = np.where(positive, (n_pos + 1.0) / (n_pos + 2.0), 1.0 / (n_neg + 2.0))
    shifted = np.asarray(score, dtype=float) - float(threshold)
    scale = float(np.std(score)) or 1.0
    z = shifted / scale

    def loss(a: np.ndarray) -> tuple[float, np.ndarray]:
        f = a[0] * z
        value = -np.sum(target * log_expit(f) + (1.0 - target) * log_expit(-f))
        return float(value), np.array([np.sum((expit(f) - target) * z)])

    fit = minimize(loss, np.ones(1), jac=True, method="L-BFGS-B", bounds=[(_MIN_SLOPE, None)])
    return float(max(fit.x[0], _MIN_SLOPE) / scale)


class MetricSumClassifier(ClassifierMixin, BaseEstimator):
    """Sum of metric columns compared with a G-mean-optimal threshold (seed 000, Fig. 3).

    Parameters
    ----------
    features : sequence of str or None
        With a DataFrame, the columns to add (seed 000: ``("q1", "q2")``); None adds every
        column. With an array every column is added and ``features``, if given, names them.

    Attributes
    ----------
    threshold_ : float
        Predicted ``classes_[1]`` (success) when the score is ``>= threshold_``.
    gmean_ : float
        √(TPR·(1 − FPR)) on the training set at ``threshold_``.
    calibration_coef_, calibration_intercept_ : float
        P(success | score) = expit(coef · score + intercept) with coef > 0 and the 0.5 crossing,
        −intercept / coef, at ``threshold_`` (:func:`platt_slope`): ``predict`` says success
        exactly where ``predict_proba`` gives success a probability of at least 0.5 (up to
        rounding of intercept / coef, which can move the crossing by ~1e-15 of the score).
        The threshold balances recall and specificity; the slope fits the likelihood.
    classes_ : (2,) array
    n_features_in_ : int
    features_ : tuple of str
        The columns added.

    Mixins come before ``BaseEstimator``, as scikit-learn requires for its tags.
    """

    def __init__(self, features: Sequence[str] | None = None) -> None:
        self.features = features

    def __sklearn_tags__(self) -> Tags:
        tags = super().__sklearn_tags__()
        tags.classifier_tags.multi_class = False
        return tags

    def _select(self, X: pd.DataFrame | ArrayLike) -> pd.DataFrame | ArrayLike:
        if isinstance(X, pd.DataFrame) and self.features is not None:
            missing = [f for f in self.features if f not in X.columns]
            if missing:
                raise LearnError(
                    f"feature columns {missing} not in the table; it has {list(X.columns)}"
                )
            return X[list(self.features)]
        return X

    def fit(self, X: pd.DataFrame | ArrayLike, y: ArrayLike) -> MetricSumClassifier:
        """Fit the threshold and the calibration on ``X (n, k)`` metric values and labels ``y``."""
        X, y = validate_data(self, self._select(X), y, dtype=np.float64)
        check_classification_targets(y)
        if type_of_target(y) != "binary" or np.unique(y).size != 2:
            raise LearnError(
                "Only binary classification is supported. MetricSumClassifier needs two classes "
                f"(success and failure), not one class or more; got {np.unique(y).tolist()}"
            )
        if (
            self.features is not None
            and getattr(self, "feature_names_in_", None) is None
            and len(self.features) != X.shape[1]
        ):
            raise LearnError(
                f"features names {len(self.features)} columns but X has {X.shape[1]}; "
                "give one name per column or pass a DataFrame"
            )
        self.classes_ = np.unique(y)
        positive = y == self.classes_[1]
        if hasattr(self, "feature_names_in_"):
            self.features_ = tuple(str(c) for c in self.feature_names_in_)
        elif self.features is not None:
            self.features_ = tuple(self.features)
        else:
            self.features_ = tuple(f"x{i}" for i in range(X.shape[1]))
        score = X.sum(axis=1)
        self.threshold_, self.gmean_ = best_gmean_threshold(positive, score)
        coef = platt_slope(score, positive, self.threshold_)
        self.calibration_coef_ = coef
        self.calibration_intercept_ = -coef * self.threshold_
        return self

    def score_samples(self, X: pd.DataFrame | ArrayLike) -> np.ndarray:
        """Metric sum ``(n,) float`` of each row of ``X``."""
        check_is_fitted(self)
        X = validate_data(self, self._select(X), reset=False, dtype=np.float64)
        return X.sum(axis=1)

    def predict(self, X: pd.DataFrame | ArrayLike) -> np.ndarray:
        """``classes_[1]`` where the metric sum is ``>= threshold_``, else ``classes_[0]``."""
        positive = self.score_samples(X) >= self.threshold_
        return self.classes_[positive.astype(int)]

    def predict_proba(self, X: pd.DataFrame | ArrayLike) -> np.ndarray:
        """``(n, 2)`` Platt-scaled probabilities, columns in the order of ``classes_``; success's
        is ``>= 0.5`` exactly where :meth:`predict` says success."""
        score = self.score_samples(X)
        p = expit(self.calibration_coef_ * score + self.calibration_intercept_)
        # Pin the 0.5 crossing to the threshold itself, free of intercept/coef round-off.
        on_success_side = score >= self.threshold_
        p = np.where(on_success_side, np.maximum(p, 0.5), np.minimum(p, np.nextafter(0.5, 0.0)))
        return np.column_stack([1.0 - p, p])

"""The classifiers compared in seed 000 (Fig. 3), built by name.

Each factory returns an unfitted scikit-learn estimator with ``predict_proba``. Scale-sensitive
models (the linear SVC) sit in a :class:`~sklearn.pipeline.Pipeline` after a
:class:`~sklearn.preprocessing.StandardScaler`; trees and the metric sum do not, because a
threshold on raw metric values is what the paper reports. Not for fitting or evaluating (see
:mod:`grasplens.learn.evaluation`).
"""

from __future__ import annotations

from collections.abc import Callable

from sklearn.base import ClassifierMixin
from sklearn.calibration import CalibratedClassifierCV
from sklearn.ensemble import RandomForestClassifier
from sklearn.pipeline import Pipeline
from sklearn.preprocessing import StandardScaler
from sklearn.svm import SVC
from sklearn.tree import DecisionTreeClassifier

from grasplens.errors import LearnError
from grasplens.learn.threshold import MetricSumClassifier

__all__ = ["CALIBRATION_FOLDS", "MODELS", "MODEL_LABELS", "make_model"]

#: Folds of the sigmoid calibration of the SVC; the training set needs this many of each class.
CALIBRATION_FOLDS = 3


def _threshold(random_state: int | None) -> ClassifierMixin:
    return MetricSumClassifier()


def _svc(random_state: int | None) -> ClassifierMixin:
    # SVC(probability=True) is deprecated in scikit-learn 1.9; this is its documented
    # replacement: the SVC refit on all data, a sigmoid fit on cross-validated decisions.
    svc = SVC(kernel="linear", random_state=random_state)
    calibrated = CalibratedClassifierCV(svc, method="sigmoid", cv=CALIBRATION_FOLDS, ensemble=False)
    return Pipeline([("scale", StandardScaler()), ("svc", calibrated)])


def _rf(random_state: int | None) -> ClassifierMixin:
    return RandomForestClassifier(n_estimators=100, random_state=random_state)


def _dt(random_state: int | None) -> ClassifierMixin:
    return DecisionTreeClassifier(random_state=random_state)


#: Model name → factory ``(random_state) -> unfitted estimator``.
MODELS: dict[str, Callable[[int | None], ClassifierMixin]] = {
    "threshold": _threshold,
    "svc": _svc,
    "rf": _rf,
    "dt": _dt,
}

#: Model name → label for legends and tables.
MODEL_LABELS: dict[str, str] = {
    "threshold": "Metric sum threshold",
    "svc": "Linear SVC",
    "rf": "Random forest",
    "dt": "Decision tree",
}


def make_model(name: str, random_state: int | None = 0) -> ClassifierMixin:
    """Unfitted classifier ``name`` (one of :data:`MODELS`) seeded with ``random_state``.

    Raises
    ------
    LearnError
        ``name`` is not a key of :data:`MODELS`.
    """
    try:
        factory = MODELS[name]
    except (KeyError, TypeError):
        raise LearnError(f"unknown model {name!r}; expected one of {sorted(MODELS)}") from None
    return factory(random_state)

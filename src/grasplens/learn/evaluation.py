"""Fit the seed-000 classifiers on a table of grasp metrics and score them on a held-out split.

One stratified train/test split is drawn; every model is fitted on the training rows and scored
on the test rows: ROC curve and AUC from the probability of success, confusion matrix and
accuracy from the predictions. Not for plotting (see :mod:`grasplens.learn.plots`) or saving
models (see :mod:`grasplens.learn.persistence`).
"""

from __future__ import annotations

import json
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd
from sklearn.base import ClassifierMixin
from sklearn.metrics import accuracy_score, confusion_matrix, roc_auc_score, roc_curve
from sklearn.model_selection import train_test_split

from grasplens.errors import LearnError
from grasplens.learn.models import CALIBRATION_FOLDS, MODELS, make_model

__all__ = [
    "DEFAULT_FEATURES",
    "DEFAULT_MODELS",
    "MIN_PER_CLASS",
    "EvaluationResult",
    "ModelEvaluation",
    "labels_from_table",
    "train_and_evaluate",
]

#: Seed 000 keeps regularity and distance; the area was not predictive for the soft hand.
DEFAULT_FEATURES: tuple[str, ...] = ("q1", "q2")
DEFAULT_MODELS: tuple[str, ...] = ("threshold", "svc", "rf", "dt")
#: Fewest examples of each class in the table: the training split must hold
#: ``CALIBRATION_FOLDS`` of each for the SVC's calibration and the test split at least one.
MIN_PER_CLASS = CALIBRATION_FOLDS + 2


@dataclass(frozen=True)
class ModelEvaluation:
    """Scores of one fitted model on the test split.

    Attributes
    ----------
    name : str
    fpr, tpr : (m,) float
        ROC curve points (``roc_curve`` of the probability of success, intermediate points kept).
    auc : float
    confusion : (2, 2) int
        ``sklearn.metrics.confusion_matrix`` layout: rows the **actual** class, columns the
        **predicted** class, order (unsuccessful, successful). ``confusion[1, 0]`` is a
        successful grasp predicted to fail. :attr:`confusion_table` gives seed 000's Table I
        layout (rows predicted, columns actual).
    accuracy : float
    """

    name: str
    fpr: np.ndarray
    tpr: np.ndarray
    auc: float
    confusion: np.ndarray
    accuracy: float

    @property
    def confusion_table(self) -> np.ndarray:
        """(2, 2) int, Table I layout: rows predicted, columns actual (unsuccessful, successful)."""
        return self.confusion.T

    def to_dict(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "auc": self.auc,
            "accuracy": self.accuracy,
            "roc": {"fpr": self.fpr.tolist(), "tpr": self.tpr.tolist()},
            "confusion_actual_rows": self.confusion.tolist(),
            "confusion_predicted_rows": self.confusion_table.tolist(),
        }


@dataclass(frozen=True)
class EvaluationResult:
    """Fitted models and their test scores.

    Attributes
    ----------
    features : tuple of str
        Metric columns the models were fitted on, in order.
    models : dict str → fitted estimator
    evaluations : dict str → ModelEvaluation
    train_index, test_index : pandas Index
        Row labels of the input table in each split.
    n_dropped : int
        Rows left out because a feature was missing or not finite.
    """

    features: tuple[str, ...]
    models: dict[str, ClassifierMixin]
    evaluations: dict[str, ModelEvaluation]
    train_index: pd.Index
    test_index: pd.Index
    test_size: float
    random_state: int | None
    n_dropped: int = 0
    class_counts: dict[str, int] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        """The numbers (not the models) as JSON-ready types."""
        return {
            "features": list(self.features),
            "test_size": self.test_size,
            "random_state": self.random_state,
            "n_train": len(self.train_index),
            "n_test": len(self.test_index),
            "n_dropped": self.n_dropped,
            "class_counts": dict(self.class_counts),
            "confusion_layout": {
                "confusion_actual_rows": "rows actual, columns predicted; "
                "order (unsuccessful, successful)",
                "confusion_predicted_rows": "rows predicted, columns actual (the paper "
                '"Soft-gripper visual metrics", Table I)',
            },
            "models": {name: ev.to_dict() for name, ev in self.evaluations.items()},
        }

    def to_json(self, indent: int | None = 2) -> str:
        return json.dumps(self.to_dict(), indent=indent)


def labels_from_table(df: pd.DataFrame, label: str = "label") -> pd.Series:
    """``(n,) int`` labels, 1 = success, 0 = failure.

    Taken from column ``label`` (values 0/1 or bool) when present, else derived from an
    ``outcome`` column as ``outcome == "success"``.

    Raises
    ------
    LearnError
        Neither column exists, or ``label`` holds values other than 0 and 1.
    """
    if label in df.columns:
        values = df[label]
        if values.isna().any() or not values.isin([0, 1]).all():
            bad = sorted(set(values[~values.isin([0, 1])].astype(str)))[:5]
            raise LearnError(
                f"label column {label!r} must hold 0 (failure) or 1 (success); found {bad}"
            )
        return values.astype(int)
    if "outcome" in df.columns:
        return (df["outcome"] == "success").astype(int)
    raise LearnError(
        f"no label column {label!r} and no 'outcome' column; columns are {list(df.columns)}"
    )


def _evaluate(name: str, model: ClassifierMixin, X: pd.DataFrame, y: np.ndarray) -> ModelEvaluation:
    classes = list(model.classes_)
    p_success = model.predict_proba(X)[:, classes.index(1)]
    fpr, tpr, _ = roc_curve(y, p_success, drop_intermediate=False)
    predicted = model.predict(X)
    return ModelEvaluation(
        name=name,
        fpr=fpr,
        tpr=tpr,
        auc=float(roc_auc_score(y, p_success)),
        confusion=confusion_matrix(y, predicted, labels=[0, 1]),
        accuracy=float(accuracy_score(y, predicted)),
    )


def train_and_evaluate(
    df: pd.DataFrame,
    features: Sequence[str] = DEFAULT_FEATURES,
    label: str = "label",
    models: Sequence[str] = DEFAULT_MODELS,
    test_size: float = 0.3,
    random_state: int | None = 0,
    progress: Callable[[int, int], None] | None = None,
) -> EvaluationResult:
    """Fit ``models`` on a stratified split of ``df`` and score them on the held-out part.

    Parameters
    ----------
    df : DataFrame
        One row per grasp: the ``features`` columns (metric values) and the label (see
        :func:`labels_from_table`).
    features : sequence of str
        Metric columns, e.g. ``("q1", "q2")``; the metric-sum model adds all of them.
    models : sequence of str
        Names from :data:`grasplens.learn.models.MODELS`.
    test_size : float in (0, 1)
        Fraction of rows held out (seed 000: 25 of 82).
    progress : callable, optional
        Called as ``progress(done, len(models))`` after each model is fitted and scored.

    Raises
    ------
    LearnError
        A feature column is missing, a model name is unknown, the table has one class only or
        fewer than :data:`MIN_PER_CLASS` rows of a class, or a model cannot be fitted.
    """
    features = tuple(features)
    if not features:
        raise LearnError("features is empty; name at least one metric column, e.g. ('q1', 'q2')")
    missing = [f for f in features if f not in df.columns]
    if missing:
        raise LearnError(f"feature columns {missing} not in the table; it has {list(df.columns)}")
    if not 0.0 < test_size < 1.0:
        raise LearnError(f"test_size must be in (0, 1); got {test_size}")
    estimators = {name: make_model(name, random_state) for name in models}
    if not estimators:
        raise LearnError(f"models is empty; choose from {tuple(MODELS)}")

    y_all = labels_from_table(df, label)
    X_all = df.loc[:, list(features)].apply(pd.to_numeric, errors="coerce").astype(float)
    keep = np.isfinite(X_all.to_numpy()).all(axis=1)
    X_all, y_all = X_all[keep], y_all[keep]
    counts = {"unsuccessful": int((y_all == 0).sum()), "successful": int((y_all == 1).sum())}
    if min(counts.values()) < MIN_PER_CLASS:
        raise LearnError(
            f"need at least {MIN_PER_CLASS} successful and {MIN_PER_CLASS} unsuccessful grasps "
            f"with finite {list(features)}; got {counts} ({int((~keep).sum())} rows dropped)"
        )
    try:
        X_train, X_test, y_train, y_test = train_test_split(
            X_all, y_all, test_size=test_size, stratify=y_all, random_state=random_state
        )
    except ValueError as exc:
        raise LearnError(
            f"cannot split {len(y_all)} rows {counts} with test_size={test_size}: {exc}; use a "
            "test_size nearer 0.3 or more rows"
        ) from exc
    n_train_min = int(np.bincount(y_train, minlength=2).min())
    if n_train_min < CALIBRATION_FOLDS or np.unique(y_test).size < 2:
        raise LearnError(
            f"test_size={test_size} leaves {n_train_min} of a class for training and classes "
            f"{np.unique(y_test).tolist()} for testing; use a test_size nearer 0.3 or more rows"
        )

    evaluations = {}
    for name, model in estimators.items():
        try:
            model.fit(X_train, y_train.to_numpy())
        except (ValueError, np.linalg.LinAlgError) as exc:
            raise LearnError(
                f"model {name!r} failed to fit on {len(y_train)} rows of {list(features)}: {exc}"
            ) from exc
        evaluations[name] = _evaluate(name, model, X_test, y_test.to_numpy())
        if progress is not None:
            progress(len(evaluations), len(estimators))
    return EvaluationResult(
        features=features,
        models=estimators,
        evaluations=evaluations,
        train_index=X_train.index,
        test_index=X_test.index,
        test_size=test_size,
        random_state=random_state,
        n_dropped=int((~keep).sum()),
        class_counts=counts,
    )

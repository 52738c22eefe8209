"""Classifiers that predict grasp success from quality metrics (seed 000).

:mod:`~grasplens.learn.threshold`: the metric-sum classifier with a G-mean threshold;
:mod:`~grasplens.learn.models`: the compared models by name; :mod:`~grasplens.learn.evaluation`:
split, fit, ROC/AUC/confusion/accuracy; :mod:`~grasplens.learn.plots`: ROC and confusion
figures; :mod:`~grasplens.learn.persistence`: safe saving and loading.

Seed 003's success predictor from operating parameters: :mod:`~grasplens.learn.fnn_data` (the
table), :mod:`~grasplens.learn.fnn` (the feed-forward network; torch is imported only when it
is used), :mod:`~grasplens.learn.fnn_files` (its weights-only model folder),
:mod:`~grasplens.learn.fnn_study` (the network beside logistic regression and gradient
boosting, and the best settings).

Seed 002's curvature-to-success regression: :mod:`~grasplens.learn.lssvm` (LS-SVM with an RBF
kernel, one-sample online updates, closed-form leave-one-out and k-fold MSE).

Every name is imported from its module on first use (``_EXPORTS``; see
:mod:`grasplens`), so importing the package loads none of them.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from grasplens.errors import LearnError
    from grasplens.learn.evaluation import (
        DEFAULT_FEATURES,
        DEFAULT_MODELS,
        MIN_PER_CLASS,
        EvaluationResult,
        ModelEvaluation,
        labels_from_table,
        train_and_evaluate,
    )
    from grasplens.learn.fnn import FNNClassifier
    from grasplens.learn.fnn_data import (
        FNN_FEATURES,
        FNN_LABEL,
        OBJECT_TYPES,
        load_fnn_table,
        split_fnn_table,
        synthetic_fnn_table,
    )
    from grasplens.learn.fnn_files import load_fnn, save_fnn
    from grasplens.learn.fnn_study import FnnStudy, SettingsGrid, best_settings, run_study
    from grasplens.learn.lssvm import LSSVMRegressor
    from grasplens.learn.models import MODEL_LABELS, MODELS, make_model
    from grasplens.learn.persistence import (
        load_model,
        load_threshold_json,
        save_model,
        save_threshold_json,
    )
    from grasplens.learn.plots import confusion_figure, roc_figure
    from grasplens.learn.threshold import MetricSumClassifier, best_gmean_threshold

__all__ = [
    "DEFAULT_FEATURES",
    "DEFAULT_MODELS",
    "FNN_FEATURES",
    "FNN_LABEL",
    "MIN_PER_CLASS",
    "MODELS",
    "MODEL_LABELS",
    "OBJECT_TYPES",
    "EvaluationResult",
    "FNNClassifier",
    "FnnStudy",
    "LSSVMRegressor",
    "LearnError",
    "MetricSumClassifier",
    "ModelEvaluation",
    "SettingsGrid",
    "best_gmean_threshold",
    "best_settings",
    "confusion_figure",
    "labels_from_table",
    "load_fnn",
    "load_fnn_table",
    "load_model",
    "load_threshold_json",
    "make_model",
    "roc_figure",
    "run_study",
    "save_fnn",
    "save_model",
    "save_threshold_json",
    "split_fnn_table",
    "synthetic_fnn_table",
    "train_and_evaluate",
]

#: Where each lazily imported name of ``__all__`` is defined.
_EXPORTS: dict[str, str] = {
    "DEFAULT_FEATURES": "grasplens.learn.evaluation",
    "DEFAULT_MODELS": "grasplens.learn.evaluation",
    "FNN_FEATURES": "grasplens.learn.fnn_data",
    "FNN_LABEL": "grasplens.learn.fnn_data",
    "MIN_PER_CLASS": "grasplens.learn.evaluation",
    "MODELS": "grasplens.learn.models",
    "MODEL_LABELS": "grasplens.learn.models",
    "OBJECT_TYPES": "grasplens.learn.fnn_data",
    "EvaluationResult": "grasplens.learn.evaluation",
    "FNNClassifier": "grasplens.learn.fnn",
    "FnnStudy": "grasplens.learn.fnn_study",
    "LSSVMRegressor": "grasplens.learn.lssvm",
    "LearnError": "grasplens.errors",
    "MetricSumClassifier": "grasplens.learn.threshold",
    "ModelEvaluation": "grasplens.learn.evaluation",
    "SettingsGrid": "grasplens.learn.fnn_study",
    "best_gmean_threshold": "grasplens.learn.threshold",
    "best_settings": "grasplens.learn.fnn_study",
    "confusion_figure": "grasplens.learn.plots",
    "labels_from_table": "grasplens.learn.evaluation",
    "load_fnn": "grasplens.learn.fnn_files",
    "load_fnn_table": "grasplens.learn.fnn_data",
    "load_model": "grasplens.learn.persistence",
    "load_threshold_json": "grasplens.learn.persistence",
    "make_model": "grasplens.learn.models",
    "roc_figure": "grasplens.learn.plots",
    "run_study": "grasplens.learn.fnn_study",
    "save_fnn": "grasplens.learn.fnn_files",
    "save_model": "grasplens.learn.persistence",
    "save_threshold_json": "grasplens.learn.persistence",
    "split_fnn_table": "grasplens.learn.fnn_data",
    "synthetic_fnn_table": "grasplens.learn.fnn_data",
    "train_and_evaluate": "grasplens.learn.evaluation",
}

if not TYPE_CHECKING:  # type checkers see the imports above, not a catch-all __getattr__

    def __getattr__(name: str) -> object:
        from grasplens import _lazy_attribute

        return _lazy_attribute(__name__, _EXPORTS, name)

    def __dir__() -> list[str]:
        return sorted({*globals(), *__all__})

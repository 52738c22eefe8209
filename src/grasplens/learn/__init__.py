"""Classifiers that predict grasp success from quality metrics (seed 000).

:mod:`~grasplens.learn.threshold`: the metric-sum classifier with a G-mean threshold;
:mod:`~grasplens.learn.models`: the compared models by name; :mod:`~grasplens.learn.evaluation`:
split, fit, ROC/AUC/confusion/accuracy; :mod:`~grasplens.learn.plots`: ROC and confusion
figures; :mod:`~grasplens.learn.persistence`: safe saving and loading.
"""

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
    "MIN_PER_CLASS",
    "MODELS",
    "MODEL_LABELS",
    "EvaluationResult",
    "LearnError",
    "MetricSumClassifier",
    "ModelEvaluation",
    "best_gmean_threshold",
    "confusion_figure",
    "labels_from_table",
    "load_model",
    "load_threshold_json",
    "make_model",
    "roc_figure",
    "save_model",
    "save_threshold_json",
    "train_and_evaluate",
]

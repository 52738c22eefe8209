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

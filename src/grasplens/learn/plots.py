"""Figures of an :class:`~grasplens.learn.evaluation.EvaluationResult`: ROC curves of every
model (seed 000 Fig. 3) and one model's confusion matrix (seed 000 Table I).

Figures are :class:`matplotlib.figure.Figure` objects on an Agg canvas, made without pyplot, so
nothing enters pyplot's global figure list (safe in workers and threads). Not for computing the
scores (see :mod:`grasplens.learn.evaluation`).
"""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from grasplens.errors import LearnError
from grasplens.figures import new_figure
from grasplens.learn.evaluation import EvaluationResult
from grasplens.learn.models import MODEL_LABELS

__all__ = ["confusion_figure", "roc_figure"]

_CLASS_NAMES = ("Unsuccessful", "Successful")
_MARKED_POINTS = 30  # ROC curves with at most this many points get a marker per point


def roc_figure(result: EvaluationResult) -> Figure:
    """ROC curve of every evaluated model on the test split, AUC in the legend, chance line.

    Each curve joins its ROC points by straight segments: the area under that polyline is the
    trapezoidal AUC of the legend (a step plot would draw less area, e.g. a 3-point curve under
    the chance line while its legend says AUC 0.76). Every point is marked, so a curve with few
    distinct scores (a decision tree) shows where its thresholds are.
    """
    fig = new_figure(5.5, 5.0)
    ax = fig.add_subplot(1, 1, 1)
    for name, ev in result.evaluations.items():
        label = f"{MODEL_LABELS.get(name, name)} (AUC = {ev.auc:.2f})"
        marker = "o" if len(ev.fpr) <= _MARKED_POINTS else None
        ax.plot(ev.fpr, ev.tpr, marker=marker, markersize=3, label=label)
    ax.plot([0, 1], [0, 1], linestyle="--", color="#7f7f7f", label="Chance (AUC = 0.50)")
    ax.set_xlim(-0.01, 1.01)
    ax.set_ylim(-0.01, 1.01)
    ax.set_xlabel("False positive rate (1 − specificity)")
    ax.set_ylabel("True positive rate (recall)")
    ax.set_title(f"ROC on the held-out grasps (n = {len(result.test_index)})")
    ax.legend(loc="lower right", fontsize="small")
    fig.tight_layout()
    return fig


def confusion_figure(result: EvaluationResult, model: str = "threshold") -> Figure:
    """Confusion matrix of ``model`` in seed 000's Table I layout: rows predicted, columns actual.

    Raises
    ------
    LearnError
        ``model`` was not evaluated in ``result``.
    """
    if model not in result.evaluations:
        raise LearnError(
            f"model {model!r} not in the evaluation; it has {sorted(result.evaluations)}"
        )
    ev = result.evaluations[model]
    table = ev.confusion_table
    fig = new_figure(4.6, 4.0)
    ax = fig.add_subplot(1, 1, 1)
    ax.imshow(table, cmap="Blues", vmin=0, vmax=max(int(table.max()), 1))
    threshold = table.max() / 2.0
    for (r, c), count in np.ndenumerate(table):
        color = "white" if count > threshold else "black"
        ax.text(c, r, str(int(count)), ha="center", va="center", fontsize=14, color=color)
    ax.set_xticks([0, 1], _CLASS_NAMES)
    ax.set_yticks([0, 1], _CLASS_NAMES)
    ax.set_xlabel("Actual class")
    ax.set_ylabel("Predicted class")
    ax.set_title(f"{MODEL_LABELS.get(model, model)}: accuracy {ev.accuracy:.0%}")
    fig.tight_layout()
    return fig

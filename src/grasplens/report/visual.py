"""Report section of seed 000's experiment: visual metrics, classifiers, explanations.

For a database of grasps with Q1-Q3 (e.g. the soft hand on the planar shapes): which metric
predicts success (AUC next to the paper's finding), the classifiers' ROC curves, confusion
matrix and accuracy on held-out grasps, and contrastive explanations with pictures from below.
The numbers come from :mod:`grasplens.analysis`, :mod:`grasplens.learn` and
:mod:`grasplens.explain`; this module lays them out.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from typing import Any, TypeAlias

import numpy as np
import pandas as pd

from grasplens.figures import figure_to_png
from grasplens.report.html import Section, image_html, paragraph_html, table_html
from grasplens.report.papers import PAPERS

__all__ = ["PAPER_FINDING", "visual_sections"]

#: Seed 000, section II.B and IV: which visual metrics predicted the real soft hand's success.
PAPER_FINDING = {"q1": "predictive", "q2": "predictive", "q3": "not predictive"}
_PAPER = PAPERS["seed000"]

Outs: TypeAlias = str | os.PathLike[str] | Sequence[str | os.PathLike[str]]


def _auc_table(table: pd.DataFrame) -> pd.DataFrame:
    from grasplens.analysis import metric_auc
    from grasplens.explain.templates import feature_phrase

    auc = metric_auc(table, ["q1", "q2", "q3"], by=None)
    auc["the paper"] = auc["metric"].map(PAPER_FINDING)
    auc["metric"] = [f"{m.upper()}: {feature_phrase(m)}" for m in auc["metric"]]
    shown = auc[["metric", "n", "n_success", "n_failure", "auc", "the paper"]]
    return shown.rename(
        columns={"n": "grasps", "n_success": "successes", "n_failure": "failures", "auc": "AUC"}
    )


def _explanations(
    model: Any,
    table: pd.DataFrame,
    features: Sequence[str],
    outs: Sequence[str | os.PathLike[str]],
    n: int,
) -> list[str]:
    """HTML of up to ``n`` explanations: predicted failures first, then predicted successes."""
    from grasplens.explain import explain, explanation_figure
    from grasplens.explain.labels import grasp_label
    from grasplens.explain.pipeline import grasp_picture

    X = table[list(features)]
    ids = [str(i) for i in table.index]
    predictions = np.asarray(model.predict(X))
    chosen = [ids[i] for i in np.flatnonzero(predictions == 0)[: (n + 1) // 2]]
    chosen += [ids[i] for i in np.flatnonzero(predictions == 1)[: n - len(chosen)]]
    parts = []
    for query in chosen:
        exp = explain(model, X, ids, query, features)
        fig = explanation_figure(
            exp,
            query_image=grasp_picture(outs, exp.query_id),
            alternative_image=grasp_picture(outs, exp.alternative_id),
            sentence=False,  # the caption below prints it, as selectable text
        )
        alt = f"explanation of {grasp_label(query)}"
        parts.append(image_html(figure_to_png(fig), alt, exp.sentence))
    return parts


def visual_sections(
    outs: Outs,
    *,
    features: Sequence[str] = ("q1", "q2"),
    models: Sequence[str] = ("threshold", "svc", "rf", "dt"),
    explanations: int = 2,
    random_state: int = 0,
) -> list[Section]:
    """The "Visual metrics and explanations" section for databases whose trials have Q1-Q3."""
    from grasplens.learn import confusion_figure, roc_figure, train_and_evaluate
    from grasplens.learn.pipeline import training_table

    outs = [outs] if isinstance(outs, (str, os.PathLike)) else list(outs)
    table = training_table(outs, ["q1", "q2", "q3"])
    table = table[np.isfinite(table[["q1", "q2", "q3"]].to_numpy(dtype=float)).all(axis=1)]
    title = f"Visual metrics and explanations: {_PAPER.short}"
    html = [
        paragraph_html(
            f"{len(table)} simulated grasps with three finger contacts' metrics seen from "
            "below the table: Q1 regularity of the grasp polygon, Q2 centroid-to-centre-of-mass "
            "distance score, Q3 area of the grasp polygon. AUC of each metric alone against "
            f"the simulated outcome, next to what {_PAPER.ref()} found with a real soft hand."
        ),
        table_html(_auc_table(table), float_format="{:.3f}", caption="Which metric predicts"),
    ]
    try:
        result = train_and_evaluate(
            table, features, label="label", models=models, random_state=random_state
        )
    except Exception as exc:  # too few grasps of a class: say so instead of failing the report
        html.append(paragraph_html(f"No classifiers: {exc}", note=True))
        return [Section(title, "".join(html))]
    from grasplens.learn.models import MODEL_LABELS

    scores = pd.DataFrame(
        [
            (MODEL_LABELS.get(name, name), ev.auc, ev.accuracy)
            for name, ev in result.evaluations.items()
        ],
        columns=["model", "AUC", "accuracy"],
    )
    html += [
        paragraph_html(
            f"Classifiers on {', '.join(f.upper() for f in features)}, tested on "
            f"{len(result.test_index)} held-out grasps ({_PAPER.ref('Fig. 3 and Table I')})."
        ),
        table_html(scores, float_format="{:.3f}", caption="Held-out AUC and accuracy"),
        image_html(figure_to_png(roc_figure(result)), "ROC curves", "ROC curves"),
        image_html(
            figure_to_png(confusion_figure(result, model="threshold")),
            "confusion matrix",
            "Confusion matrix of the metric-sum threshold classifier",
        ),
    ]
    if explanations:
        html.append(paragraph_html(f"Contrastive explanations ({_PAPER.ref('Figs. 4-5')}):"))
        html += _explanations(result.models["threshold"], table, features, outs, explanations)
    return [Section(title, "".join(html))]

"""Report sections of the transfer analysis: the context-transfer paper's Tables 2-4 (
:data:`~grasplens.report.papers.PAPERS` ``"seed001"``) and the MCC heat-map.

Numbers come from :mod:`grasplens.analysis`; this module only lays them out as HTML.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from typing import TypeAlias

import numpy as np

from grasplens._numbers import UNDEFINED
from grasplens.report.html import Section, image_html, paragraph_html, table_html
from grasplens.report.outcomes import relabel_hands
from grasplens.report.papers import PAPERS
from grasplens.report.plots import figure_to_png, mcc_heatmap_figure

__all__ = ["transfer_sections"]

_TRANSFER = PAPERS["seed001"]

Outs: TypeAlias = str | os.PathLike[str] | Sequence[str | os.PathLike[str]]


def _format_mcc(value: float) -> str:
    return UNDEFINED if value is None or np.isnan(value) else f"{value:.2f}"


def transfer_sections(outs: Outs, source: str = "free_float") -> list[Section]:
    """The "Transfer between contexts" section for one or several databases.

    Shows Table 3 (confusion matrices), Table 4 (MCC, as a table and a heat-map) and
    TP/(TP+FP). A database with only the source context gets a note instead of tables.
    """
    from grasplens.analysis import transfer_tables
    from grasplens.analysis.pipeline import load_trials

    trials = load_trials(outs)
    contexts = sorted(trials["context"].unique())
    if source not in contexts or len(contexts) < 2:
        note = paragraph_html(
            f"No transfer analysis: it needs the source context {source!r} and at least one "
            f"other; the databases hold {contexts}.",
            note=True,
        )
        return [Section("Transfer between contexts", note)]
    tables = transfer_tables(trials, source)
    heatmap = mcc_heatmap_figure(tables["mcc"])
    html = "".join(
        [
            paragraph_html(
                f"Outcomes of the same hypotheses in {source} (source) and in each other "
                "context (target). Hypotheses colliding in either are left out. MCC 1: the "
                f"source predicts the target perfectly, 0: no better than chance, {UNDEFINED}: "
                "undefined (a row or column of the confusion matrix is empty)."
            ),
            image_html(
                figure_to_png(heatmap), "MCC heat-map", f"{_TRANSFER.ref('Table 4')} as a heat-map"
            ),
            table_html(
                relabel_hands(tables["mcc"]),
                float_format=_format_mcc,
                index=True,
                caption=f"Matthews correlation coefficient {_TRANSFER.ref('Table 4')}",
            ),
            table_html(
                relabel_hands(tables["precision"]),
                float_format=_format_mcc,
                index=True,
                caption="TP/(TP+FP): the chance that a source success also succeeds in the target",
            ),
            table_html(
                relabel_hands(tables["confusion"]),
                float_format="{:.0f}",
                index=True,
                caption=f"Confusion matrices {_TRANSFER.ref('Table 3')}: rows target success / "
                "failure, columns source success / failure",
            ),
        ]
    )
    return [Section("Transfer between contexts", html)]

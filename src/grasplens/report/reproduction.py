"""Report sections of the context-transfer paper's reproduction (:data:`~grasplens.report.papers.
PAPERS` ``"seed001"``): our Tables 2-4 beside the paper's printed numbers.

The numbers come from :func:`grasplens.analysis.paper_seed001.compare` and
:func:`~grasplens.analysis.paper_seed001.pattern_table` (what :func:`grasplens.reproduce`
computes); this module only lays them out as HTML, with the paper's value, ours and the
difference side by side in every cell, and a scatter of ours against the paper's. Not for running
the reproduction or computing anything new.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import pandas as pd

from grasplens._numbers import UNDEFINED
from grasplens.analysis.paper_seed001 import side_by_side
from grasplens.figures import figure_to_png, new_figure
from grasplens.report.html import Section, image_html, paragraph_html, table_html
from grasplens.report.papers import PAPERS
from grasplens.report.reproduction_text import DISPLAY, cell_text, verdict

__all__ = ["comparison_figure", "reproduction_sections"]

_TRANSFER = PAPERS["seed001"]

#: table -> (caption, value columns, their header labels, format of each, scale of each)
_TITLES = {
    "table2": "Table 2: success % without / with colliding grasps; diff = ours - paper "
    "(percentage points)",
    "table3": "Table 3: confusion matrices, TP FN / FP TN (rows: table success / failure; columns: "
    "float success / failure), counts; diff = ours - paper as a share of the matrix "
    "(points), since the runs differ in size",
    "table4": f"Table 4: MCC of float -> table; diff = ours - paper; {UNDEFINED}: undefined",
}


def _shown(comparison: pd.DataFrame, name: str) -> pd.DataFrame:
    """The side-by-side frame of one table with every cell already formatted as text."""
    values, headers, formats = DISPLAY[name]
    wide = side_by_side(comparison, values)
    scales = [100.0 if v == "share_difference" else 1.0 for v in values]
    shown = pd.DataFrame(index=wide.index)
    for group, value in wide.columns:
        j = values.index(value)
        shown[(group, headers[j])] = [
            cell_text(v, formats[j], scales[j]) for v in wide[(group, value)]
        ]
    shown.columns = pd.MultiIndex.from_tuples(shown.columns)
    return shown


def comparison_figure(comparison: Mapping[str, pd.DataFrame]) -> Any:
    """Ours against the paper's: Table 2 (success % without collisions, by context) and Table 4
    (MCC, by table context), one point per cell, the diagonal = agreement."""
    fig = new_figure(10, 4.6)
    panels = [
        ("table2", "Table 2: success % without collisions", (0, 100)),
        ("table4", "Table 4: MCC float -> table", (-0.2, 1.0)),
    ]
    for i, (name, title, (low, high)) in enumerate(panels):
        ax = fig.add_subplot(1, 2, i + 1)
        frame = comparison[name]
        if name == "table2":
            frame = frame[frame["measure"] == "without collisions"]
        for context, group in frame.groupby("context", sort=False):
            ok = group["ours"].notna() & group["paper"].notna()
            ax.scatter(group.loc[ok, "paper"], group.loc[ok, "ours"], label=str(context), s=28)
        ax.plot([low, high], [low, high], color="#888", linewidth=1, linestyle="--")
        ax.set_xlim(low, high)
        ax.set_ylim(low, high)
        ax.set_xlabel("paper")
        ax.set_ylabel("ours")
        ax.set_title(title)
        ax.legend(loc="upper left", fontsize=8)
    fig.tight_layout()
    return fig


def _patterns_html(patterns: pd.DataFrame) -> str:
    frame = pd.DataFrame(
        {
            "finding": patterns["pattern"],
            "paper": [
                f"{verdict(h)}: {e}"
                for h, e in zip(patterns["paper_holds"], patterns["paper_evidence"], strict=True)
            ],
            "ours": [
                f"{verdict(h)}: {e}"
                for h, e in zip(patterns["ours_holds"], patterns["ours_evidence"], strict=True)
            ],
            "the paper's claim and the test": patterns["claim"],
        }
    )
    return table_html(frame, caption="The paper's findings, tested on its numbers and on ours")


def reproduction_sections(
    comparison: Mapping[str, pd.DataFrame],
    patterns: pd.DataFrame,
    setup: pd.DataFrame,
    *,
    notes: Sequence[str] = (),
    hypotheses: int | None = None,
) -> list[Section]:
    """The sections of the context-transfer paper's reproduction.

    comparison : :func:`grasplens.analysis.paper_seed001.compare`.
    patterns : :func:`grasplens.analysis.paper_seed001.pattern_table`.
    setup : one row per object (what stands for it, its mass, the side and upright poses).
    notes : sentences shown as warnings (e.g. two labels on one stable pose).
    hypotheses : hypotheses per object, context and preshape of our runs.
    """
    count = f"{hypotheses:,} hypotheses per object, context and preshape" if hypotheses else ""
    intro = [
        paragraph_html(
            f'Reference: "{_TRANSFER.title}" ({_TRANSFER.short}), Tables 2, 3 and 4: grasps '
            "of the KIT objects corny, cup and tomato with the Schunk PG 70 and SDH-2, "
            "simulated free-floating and on a table. Every table below shows, in each cell, the "
            f"paper's number, ours and the difference (ours - paper). Ours: {count}; the paper "
            "used 100,000 free-floating simulations per object and strategy. Our parallel "
            "jaw, fully open at 6.8 cm, stands for the PG 70 (the paper's one preshape of it) "
            "and our three-finger hand for the SDH-2, in the paper's four preshapes; float "
            "is our free_float, side and upright are table:K contexts chosen from the object's "
            "stable poses (upright: the object's +z within 30 degrees of up; side: its z axis "
            "within 30 degrees of horizontal; the most probable of each)."
        ),
        table_html(setup, caption="What stands for each of the paper's objects, and its poses"),
        *(paragraph_html(n, note=True) for n in notes),
        image_html(
            figure_to_png(comparison_figure(comparison)),
            alt="Ours against the paper's numbers",
            caption="Each point is one cell; on the dashed line ours equals the paper's.",
        ),
        _patterns_html(patterns),
    ]
    sections = [Section(f"{_TRANSFER.short} reproduced: setup and findings", "".join(intro))]
    titles = {
        "table2": "Table 2 beside the paper's: success rates",
        "table3": "Table 3 beside the paper's: confusion matrices",
        "table4": "Table 4 beside the paper's: MCC",
    }
    for name, title in titles.items():
        caption = _TITLES[name]
        body = table_html(_shown(comparison[name], name), index=True, caption=caption)
        sections.append(Section(title, body))
    return sections

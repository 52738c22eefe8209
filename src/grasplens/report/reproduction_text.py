"""The context-transfer paper's reproduction as terminal text: Tables 2-4 beside the paper's,
and its findings.

The numbers come from :func:`grasplens.analysis.paper_seed001.compare` and
:func:`~grasplens.analysis.paper_seed001.pattern_table` (what :mod:`grasplens.reproduce`
computes); this module only lays them out as fixed-width text, one column group per gripper and
preshape as in the paper, for ``grasplens reproduce``'s output. Not for the HTML report (that
is :mod:`grasplens.report.reproduction`) or computing anything.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import pandas as pd

from grasplens._numbers import UNDEFINED
from grasplens.analysis import paper_seed001 as paper

__all__ = ["DISPLAY", "cell_text", "comparison_text", "findings_lines", "verdict"]

#: How each table is shown beside the paper's: the value columns of
#: :func:`grasplens.analysis.paper_seed001.side_by_side`, their headers and number formats
#: (Table 3's difference is a share of the matrix, in points, since the runs differ in size).
DISPLAY: dict[str, tuple[tuple[str, ...], tuple[str, ...], tuple[str, ...]]] = {
    "table2": (
        ("paper", "ours", "difference"),
        ("paper", "ours", "diff"),
        ("{:.1f}", "{:.1f}", "{:+.1f}"),
    ),
    "table3": (
        ("paper", "ours", "share_difference"),
        ("paper", "ours", "diff %"),
        ("{:.0f}", "{:.0f}", "{:+.1f}"),
    ),
    "table4": (
        ("paper", "ours", "difference"),
        ("paper", "ours", "diff"),
        ("{:.2f}", "{:.2f}", "{:+.2f}"),
    ),
}

_TITLES = {
    "table2": "Table 2: success %, ours beside the paper's (diff = ours - paper, percentage "
    "points)",
    "table3": "Table 3: confusion matrices (TP FN / FP TN; rows table success / failure, columns "
    "float success / failure), counts; diff = ours - paper as a share of the matrix, points (the "
    "JSON also has the count difference)",
    "table4": "Table 4: MCC float -> table, ours beside the paper's (diff = ours - paper)",
}
_SHORT = {"without collisions": "without coll.", "with collisions": "with coll."}


def verdict(value: Any) -> str:
    """A finding's ``holds`` value as words: True, False, or undecided (None, NaN)."""
    return {True: "holds", False: "does not hold"}.get(value, "undecided")


def findings_lines(patterns: Any) -> list[str]:
    """One ``- pattern: paper ... ; ours ...`` line per row of
    :func:`grasplens.analysis.paper_seed001.pattern_table` (a DataFrame)."""
    lines = []
    for row in patterns.itertuples(index=False):
        lines.append(
            f"- {row.pattern}: paper {verdict(row.paper_holds)} ({row.paper_evidence}); "
            f"ours {verdict(row.ours_holds)} ({row.ours_evidence})"
        )
    return lines


def cell_text(value: Any, spec: str, scale: float = 1.0) -> str:
    """``value * scale`` formatted by ``spec``; ``n/a`` (:data:`grasplens._numbers.UNDEFINED`)
    where it is undefined (None, NA, NaN)."""
    if value is None or value is pd.NA or (isinstance(value, float) and math.isnan(value)):
        return UNDEFINED
    return spec.format(float(value) * scale)


def comparison_text(comparison: Mapping[str, Any]) -> str:
    """Tables 2-4 of :func:`grasplens.analysis.paper_seed001.compare` as fixed-width text, one
    column group per gripper and preshape as in the paper; ``n/a`` where a value is undefined."""
    blocks = []
    for name, title in _TITLES.items():
        values, headers, formats = DISPLAY[name]
        wide = paper.side_by_side(comparison[name], values)
        keys = list(wide.index.names)
        groups = [paper.column_label(g, p) for g, p in paper.COLUMNS]
        body = []
        previous: tuple[Any, ...] = ()
        for key, row in zip(wide.index, wide.itertuples(index=False), strict=True):
            shown = [
                "" if previous[: i + 1] == key[: i + 1] else _SHORT.get(str(k), str(k))
                for i, k in enumerate(key)
            ]
            previous = key
            cells = []
            for j, value in enumerate(row):
                column = values[j % len(values)]
                scale = 100.0 if column == "share_difference" else 1.0
                cells.append(cell_text(value, formats[j % len(values)], scale))
            body.append(shown + cells)
        head = keys + [h for _ in groups for h in headers]
        widths = [max(len(r[i]) for r in [head, *body]) for i in range(len(head))]
        n = len(keys)
        group_widths = [
            sum(widths[n + g * len(values) : n + (g + 1) * len(values)]) + 2 * (len(values) - 1)
            for g in range(len(groups))
        ]

        def line(cells: list[str], n: int = n, widths: list[int] = widths) -> str:
            return "  ".join(
                c.ljust(w) if i < n else c.rjust(w)
                for i, (c, w) in enumerate(zip(cells, widths, strict=True))
            ).rstrip()

        top = "  ".join(
            [" " * w for w in widths[:n]]
            + [g.center(w) for g, w in zip(groups, group_widths, strict=True)]
        ).rstrip()
        rule = "  ".join("-" * w for w in widths)
        blocks.append("\n".join([title, top, line(head), rule, *(line(r) for r in body)]))
    return "\n\n".join(blocks) + "\n"

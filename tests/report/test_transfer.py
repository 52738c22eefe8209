"""The transfer section of the report: Tables 3-4 as HTML and the MCC heat-map."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from grasplens._numbers import UNDEFINED
from grasplens.analysis import mcc_table
from grasplens.database import open_run, write_batch
from grasplens.errors import ReportError
from grasplens.report import mcc_heatmap_figure, transfer_sections


def _rows(outcomes: dict[str, list[str]]) -> list[dict]:
    rows = []
    for context, values in outcomes.items():
        for i, outcome in enumerate(values):
            rows.append(
                {
                    "hypothesis_id": i,
                    "object": "box",
                    "gripper": "parallel_jaw",
                    "preshape": "c0",
                    "context": context,
                    "outcome": outcome,
                }
            )
    return rows


@pytest.fixture()
def database(tmp_path):
    s, f, c = "success", "failure_missed", "collision"
    out = tmp_path / "db"
    open_run(out, {"objects": ["box"]})
    # Source vs target, by hand: TP = 2 (ids 0, 1), FN = 1 (id 2), FP = 1 (id 3), TN = 1 (id 4);
    # id 5 collides in the target and is left out.
    write_batch(out, _rows({"free_float": [s, s, f, s, f, s], "table:0": [s, s, s, f, f, c]}))
    return out


def test_section_shows_the_hand_computed_mcc_and_heatmap(database):
    (section,) = transfer_sections(database, "free_float")
    # MCC = (2*1 - 1*1) / sqrt(3 * 3 * 2 * 2) = 1/6
    assert f"{1 / 6:.2f}" in section.html
    assert section.html.count("data:image/png;base64,") == 1
    assert "Table 3" in section.html and "Table 4" in section.html


def test_section_without_a_second_context_says_why(tmp_path):
    out = tmp_path / "db"
    open_run(out, {"objects": ["box"]})
    write_batch(out, _rows({"free_float": ["success", "failure_missed"]}))
    (section,) = transfer_sections(out, "free_float")
    assert "No transfer analysis" in section.html
    assert "data:image/png" not in section.html


def test_heatmap_draws_undefined_mcc_as_the_one_spelling_of_undefined(database):
    from grasplens.database import read

    table = mcc_table(read(database), "free_float")
    table.iloc[0, 0] = np.nan
    fig = mcc_heatmap_figure(table)
    texts = [t.get_text() for t in fig.axes[0].texts]
    assert texts == [UNDEFINED]
    # The column is the hand as a person reads it, not the stored names "parallel_jaw / c0".
    (tick,) = [t.get_text() for t in fig.axes[0].get_xticklabels()]
    assert tick == "parallel jaw, fully open"


def test_heatmap_of_an_empty_table_is_refused():
    with pytest.raises(ReportError, match="MCC table is empty"):
        mcc_heatmap_figure(pd.DataFrame())

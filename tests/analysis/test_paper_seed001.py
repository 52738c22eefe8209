"""Seed 001's printed Tables 2-4 as typed in: every cell against the paper's text, Table 4 against
the MCC of Table 3's counts, and the comparison with our tables and the paper's findings."""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from grasplens.analysis import mcc, transfer_tables
from grasplens.analysis import paper_seed001 as paper
from grasplens.errors import AnalysisError

ROOT = Path(__file__).resolve().parents[2]
SEED = ROOT.parent / "shared" / "seeds" / "001_2fd0b248b3d1d9e3.txt"


@pytest.fixture(scope="module")
def seed_text() -> str:
    if not SEED.is_file():
        pytest.skip(f"seed 001's text is not at {SEED} (outside the project's workspace)")
    return SEED.read_text(encoding="utf-8")


def _block(text: str, start: str, end: str) -> str:
    """The text of one table: from its caption to the next caption."""
    i = text.index(start)
    return text[i : text.index(end, i)]


def _in_order(block: str, needles: list[str]) -> None:
    position = 0
    for needle in needles:
        found = block.find(needle, position)
        assert found >= 0, f"{needle!r} not found in order in the paper's table"
        position = found + len(needle)


def test_every_table2_cell_is_the_printed_one(seed_text):
    block = _block(seed_text, "Tab. 2.", "Tab. 3.")
    rows = [" ".join(f"{v:.1f}%" for v in values) for values in paper.TABLE2.values()]
    _in_order(block, rows)
    # A few cells by name, as a reader would look them up.
    assert paper.TABLE2[("corny", "float")][4] == 70.3  # SDH-2 cball, without collisions
    assert paper.TABLE2[("cup", "upright")][8] == 70.4  # PG 70, without collisions
    assert paper.TABLE2[("tomato", "side")][9] == 0.1  # PG 70, with collisions


def test_every_table3_cell_is_the_printed_one(seed_text):
    block = _block(seed_text, "Tab. 3.", "Tab. 4.")
    cells = [
        f"{tp} {fn}\n{fp} {tn}"
        for matrices in paper.TABLE3.values()
        for (tp, fn), (fp, tn) in matrices
    ]
    _in_order(block, cells)
    # Table 1 spells out this very matrix: TP=74, FN=113, FP=539, TN=2507 (corny, side, cball).
    assert paper.TABLE3[("corny", "side")][2] == ((74, 113), (539, 2507))
    assert "TP=74" in seed_text and "FN=113" in seed_text and "FP=539" in seed_text


def test_every_table4_cell_is_the_printed_one(seed_text):
    block = _block(seed_text, "Tab. 4.", "that in Table 3")
    lines = [
        f"s{ctx},MCC " + " ".join("-" if v is None else f"{v:.2f}" for v in values)
        for (_, ctx), values in paper.TABLE4.items()
    ]
    _in_order(block, lines)
    assert re.search(r"supright,MCC 0\.70 0\.83 0\.64 0\.65 0\.87", block)


def test_table4_is_the_mcc_of_table3_to_the_printed_precision():
    compared = 0
    for key, matrices in paper.TABLE3.items():
        for ((tp, fn), (fp, tn)), printed in zip(matrices, paper.TABLE4[key], strict=True):
            ours = mcc(tp, fn, fp, tn)
            assert (ours is None) == (printed is None), (key, printed, ours)
            if ours is not None:
                assert abs(ours - printed) <= 0.005 + 1e-12, (key, printed, ours)
                compared += 1
    assert compared == 28  # the two '-' of corny/side are undefined MCCs, not typos


def test_tables_have_every_row_and_column_of_the_paper():
    assert set(paper.TABLE2) == {(o, c) for o in paper.OBJECTS for c in paper.CONTEXTS}
    table_rows = {(o, c) for o in paper.OBJECTS for c in paper.TABLE_CONTEXTS}
    assert set(paper.TABLE3) == table_rows == set(paper.TABLE4)
    assert all(len(v) == 2 * len(paper.COLUMNS) for v in paper.TABLE2.values())
    assert all(len(v) == len(paper.COLUMNS) for v in paper.TABLE3.values())
    cells = paper.paper_cells()
    assert [len(cells[k]) for k in ("table2", "table3", "table4")] == [90, 120, 30]
    assert cells["table4"]["value"].isna().sum() == 2
    shares = cells["table3"].groupby(["object", "context", "gripper", "preshape"])["share"].sum()
    np.testing.assert_allclose(shares.to_numpy(), 1.0, atol=1e-12)


def test_the_paper_s_findings_hold_on_its_own_numbers():
    comparison = paper.compare(
        {k: v.iloc[:0] for k, v in paper.paper_cells().items()}  # no cells of ours
    )
    table = paper.pattern_table(comparison)
    assert len(table) == len(paper.PATTERNS)
    assert table["paper_holds"].tolist() == [True] * len(paper.PATTERNS)
    assert table["ours_holds"].tolist() == [None] * len(table)  # nothing of ours to decide on
    assert "29 of 30" in table.loc[0, "paper_evidence"]
    assert "at most 3.7%" in table.loc[2, "paper_evidence"]


def _trials(outcomes: dict[str, list[str]], gripper: str = "sdh", preshape: str = "cpar"):
    rows = []
    for context, results in outcomes.items():
        for hid, outcome in enumerate(results):
            rows.append(
                {
                    "object": "corny",
                    "gripper": gripper,
                    "preshape": preshape,
                    "context": context,
                    "hypothesis_id": hid,
                    "outcome": outcome,
                }
            )
    return pd.DataFrame(rows)


S, F, C = "success", "failure_missed", "collision"


def test_compare_puts_ours_beside_every_paper_cell_with_the_difference():
    # 10 hypotheses: float 6 successes of 9 simulated; side: TP 2, FN 1, FP 3, TN 2 after the
    # collision (hypothesis 9, float) is left out; upright: everything fails.
    trials = _trials(
        {
            "float": [S, S, S, S, S, F, F, F, S, C],
            "side": [S, S, F, F, F, S, F, F, S, F],
            "upright": [F] * 10,
        }
    )
    tables = transfer_tables(trials, "float", ["side", "upright"])
    comparison = paper.compare(paper.our_cells(tables))
    t2, t3, t4 = comparison["table2"], comparison["table3"], comparison["table4"]
    assert len(t2) == 90 and len(t3) == 120 and len(t4) == 30

    def cell(frame, **where):
        mask = np.ones(len(frame), dtype=bool)
        for k, v in where.items():
            mask &= (frame[k] == v).to_numpy()
        assert mask.sum() == 1
        return frame[mask].iloc[0]

    row = cell(t2, object="corny", context="float", preshape="cpar", measure="without collisions")
    assert row["paper"] == 43.1
    assert row["ours"] == pytest.approx(100 * 6 / 9)
    assert row["difference"] == pytest.approx(100 * 6 / 9 - 43.1)
    row = cell(t2, object="corny", context="float", preshape="cpar", measure="with collisions")
    assert row["ours"] == pytest.approx(60.0)
    got = {
        name: cell(t3, object="corny", context="side", preshape="cpar", cell=name)
        for name in paper.CELLS
    }
    assert [got[n]["ours"] for n in paper.CELLS] == [3, 1, 3, 2]  # TP, FN, FP, TN
    assert got["TP"]["difference"] == 3 - 159
    assert got["TP"]["our_share"] == pytest.approx(3 / 9)
    assert got["TP"]["share_difference"] == pytest.approx(3 / 9 - 159 / 6611)
    row = cell(t4, object="corny", context="side", preshape="cpar")
    assert row["ours"] == pytest.approx(mcc(3, 1, 3, 2))
    assert row["difference"] == pytest.approx(mcc(3, 1, 3, 2) - 0.17)
    # Upright: no success in the table context, so the MCC is undefined - NaN, not 0.
    assert math.isnan(cell(t4, object="corny", context="upright", preshape="cpar")["ours"])
    # Cells we did not simulate (the cup, the PG 70) have no value of ours.
    assert t2.loc[t2["object"] == "cup", "ours"].isna().all()
    assert t4.loc[t4["gripper"] == "PG 70", "difference"].isna().all()


def test_our_gripper_names_become_the_paper_s_labels():
    trials = _trials({"float": [S, F], "side": [S, F], "upright": [F, S]}, "parallel_jaw", "c0")
    ours = paper.our_cells(transfer_tables(trials, "float", ["side", "upright"]))
    assert set(ours["table2"]["gripper"]) == {"PG 70"}
    assert set(ours["table3"]["cell"]) == set(paper.CELLS)


def test_side_by_side_lays_a_comparison_out_like_the_paper():
    comparison = paper.compare({k: v.iloc[:0] for k, v in paper.paper_cells().items()})
    wide = paper.side_by_side(comparison["table4"])
    assert list(wide.index) == list(paper.TABLE4)
    groups = list(dict.fromkeys(c[0] for c in wide.columns))
    # The PG 70's one preshape (the paper's c0) is not named: "PG 70", not "PG 70 c0".
    assert groups == [f"{g} {p}" for g, p in paper.COLUMNS[:4]] + ["PG 70"]
    assert wide.loc[("cup", "side"), ("PG 70", "paper")] == 0.86
    wide3 = paper.side_by_side(comparison["table3"])
    assert wide3.index.names == ["object", "context", "cell"]
    assert wide3.loc[("corny", "side", "FP"), ("SDH-2 cpar", "paper")] == 933


def test_a_finding_that_our_numbers_break_is_reported_as_not_holding():
    cells = paper.paper_cells()
    ours = {k: v.copy() for k, v in cells.items()}
    t2 = ours["table2"]
    pg70 = (t2["gripper"] == "PG 70") & (t2["measure"] == "with collisions")
    t2.loc[pg70, "value"] = 40.0  # the parallel jaw succeeding often even with collisions
    ours["table4"]["value"] = 0.99  # and transfer all but perfect
    table = paper.pattern_table(paper.compare(ours)).set_index("pattern")
    assert not bool(table.loc["PG 70 success with collisions tiny", "ours_holds"])
    assert not bool(table.loc["MCC float-table moderate", "ours_holds"])
    assert "at most 40.0%" in table.loc["PG 70 success with collisions tiny", "ours_evidence"]
    assert bool(table.loc["cball best without collisions", "ours_holds"])  # untouched: holds


def test_our_cells_needs_the_tables_transfer_tables_builds():
    with pytest.raises(AnalysisError, match=r"\['confusion', 'mcc'\] missing.*transfer_tables"):
        paper.our_cells({"success": pd.DataFrame()})

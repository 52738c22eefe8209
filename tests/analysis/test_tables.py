"""Seed 001's Tables 2-4 built from trials and rendered; the numbers must match the paper's."""

from __future__ import annotations

import io
import json
import math

import pandas as pd
import pytest
from numpy.testing import assert_allclose

from grasplens._numbers import UNDEFINED
from grasplens.analysis import (
    AnalysisError,
    confusion_table,
    mcc_table,
    precision_table,
    success_table,
    to_csv,
    to_json_dict,
    to_markdown,
    to_text,
)

from .conftest import COLUMNS, TABLE4, TARGETS, cells

PAPER_TARGET = {v: k for k, v in TARGETS.items()}


@pytest.fixture(scope="module")
def mcc4(paper_trials):
    return mcc_table(paper_trials, "free_float")


def test_mcc_table_reproduces_table4(mcc4):
    assert list(mcc4.index.names) == ["object", "target"]
    assert list(mcc4.columns.names) == ["gripper", "preshape"]
    assert sorted(mcc4.columns) == sorted(COLUMNS)
    for (obj, target), row in mcc4.iterrows():
        printed = dict(zip(COLUMNS, TABLE4[(obj, PAPER_TARGET[target])].split(), strict=True))
        for column, value in row.items():
            assert ("-" if math.isnan(value) else f"{value:.2f}") == printed[column]


def test_text_and_markdown_print_table4_values_and_undefined_as_n_a(mcc4):
    """The paper prints an undefined MCC as "-"; we print the project's one spelling, n/a."""
    text = to_text(mcc4)
    md = to_markdown(mcc4)
    order = list(mcc4.columns)
    for rendered, split in ((text, str.split), (md, lambda s: s.strip("|").split("|"))):
        lines = [ln for ln in rendered.splitlines() if "table:" in ln]
        assert len(lines) == 6
        for line, ((obj, target), _) in zip(lines, mcc4.iterrows(), strict=True):
            printed = dict(zip(COLUMNS, TABLE4[(obj, PAPER_TARGET[target])].split(), strict=True))
            cells_ = [c.strip() for c in split(line)][-len(order) :]
            assert cells_ == [UNDEFINED if printed[c] == "-" else printed[c] for c in order]


def test_markdown_rows_have_one_cell_per_header_column(mcc4):
    lines = [ln for ln in to_markdown(mcc4, title=False).splitlines() if ln]
    widths = {ln.count("|") for ln in lines}
    assert widths == {len(mcc4.columns) + 2 + 1}
    assert lines[1].startswith("| --- | --- | ---: |")


def test_confusion_table_lays_out_each_cell_like_table3(paper_trials):
    table = confusion_table(paper_trials, "free_float")
    for obj, target, gripper, preshape, (tp, fn, fp, tn) in cells():
        t = TARGETS[target]
        block = table.loc[(obj, t), (gripper, preshape)]
        assert block.to_numpy().tolist() == [[tp, fn], [fp, tn]]
    assert list(table.index.get_level_values(2)[:2]) == ["target success", "target failure"]
    text = to_text(table)
    assert "159" in text and "5298" in text


def test_precision_table_matches_tp_over_tp_plus_fp(paper_trials):
    table = precision_table(paper_trials, "free_float")
    assert_allclose(table.loc[("corny", "table:0"), ("sdh2", "cpar")], 159 / (159 + 933))
    assert math.isnan(table.loc[("corny", "table:0"), ("pg70", "c0")])  # "0 1 / 0 1499": TP+FP = 0
    assert table.loc[("corny", "table:0"), ("sdh2", "cparsmall")] == 0.0


def _row(i, context, outcome, preshape="c0"):
    return {
        "hypothesis_id": i,
        "object": "mug",
        "gripper": "pg70",
        "preshape": preshape,
        "context": context,
        "outcome": outcome,
    }


@pytest.fixture(scope="module")
def small():
    # free_float: 10 trials, 2 object collisions, 4 successes -> 4/8 = 50.0%, 4/10 = 40.0%.
    # table:0: 10 trials, 3 table + 1 object collision, 1 success, 1 sim_failure -> 1/6, 1/10.
    ff = ["success"] * 4 + ["object_collision"] * 2 + ["failure_missed"] * 4
    t0 = ["success"] + ["collision"] * 3 + ["object_collision"] + ["sim_failure"]
    t0 += ["failure_dropped"] * 4
    rows = [_row(i, "free_float", o) for i, o in enumerate(ff)]
    rows += [_row(i, "table:0", o) for i, o in enumerate(t0)]
    # A preshape whose trials all collide: its rate without collisions is undefined.
    rows += [_row(0, "free_float", "success", "wide"), _row(0, "table:0", "collision", "wide")]
    return pd.DataFrame(rows)


def test_success_table_by_hand(small):
    table = success_table(small, "free_float")
    assert list(table.index) == [("mug", "free_float"), ("mug", "table:0")]
    assert_allclose(table.loc[("mug", "free_float"), ("pg70", "c0", "without collisions")], 50.0)
    assert_allclose(table.loc[("mug", "free_float"), ("pg70", "c0", "with collisions")], 40.0)
    assert_allclose(table.loc[("mug", "table:0"), ("pg70", "c0", "without collisions")], 100 / 6)
    assert_allclose(table.loc[("mug", "table:0"), ("pg70", "c0", "with collisions")], 10.0)
    assert math.isnan(table.loc[("mug", "table:0"), ("pg70", "wide", "without collisions")])
    text = to_text(table)
    assert "50.0%" in text and "16.7%" in text and " -" in text


def test_success_table_puts_the_source_context_first(small):
    renamed = small.replace({"context": {"free_float": "zz_float"}})
    table = success_table(renamed, "zz_float")
    assert [c for _, c in table.index] == ["zz_float", "table:0"]


def test_json_dict_has_null_for_undefined_and_the_unrounded_numbers(mcc4):
    data = to_json_dict(mcc4)
    text = json.dumps(data, allow_nan=False)  # no NaN may leak into JSON
    assert json.loads(text) == data
    assert data["table"] == "mcc" and data["source"] == "free_float"
    by_key = {
        (c["object"], c["target"], c["gripper"], c["preshape"]): c["value"] for c in data["cells"]
    }
    assert by_key[("corny", "table:0", "sdh2", "cparsmall")] is None
    assert_allclose(by_key[("corny", "table:0", "sdh2", "cball")], 0.1302836, atol=1e-7)
    assert len(by_key) == mcc4.size


def test_csv_reads_back_the_same_numbers(mcc4, tmp_path):
    path = tmp_path / "mcc.csv"
    text = to_csv(mcc4, path)
    assert path.read_text(encoding="utf-8") == text
    back = pd.read_csv(io.StringIO(text)).set_index(["object", "target"])
    assert_allclose(back["sdh2 / cball"].to_numpy(), mcc4[("sdh2", "cball")].to_numpy())
    assert math.isnan(back.loc[("corny", "table:0"), "pg70 / c0"])


def test_a_plain_frame_needs_a_kind(mcc4):
    plain = pd.DataFrame(mcc4.to_numpy(), index=mcc4.index, columns=mcc4.columns)
    with pytest.raises(AnalysisError, match="table kind None unknown"):
        to_text(plain)
    assert "0.13" in to_text(plain, kind="mcc")


def test_markdown_of_a_flat_frame_is_its_columns_and_cells_as_written():
    flat = pd.DataFrame(
        {"metric": ["epsilon", "gws|volume"], "n": [7, 2], "auc": ["0.812", "-"]},
        index=[5, 9],  # the index is not printed
    )
    expected = (
        "| metric | n | auc |\n|---|---|---|\n| epsilon | 7 | 0.812 |\n| gws\\|volume | 2 | - |\n"
    )
    assert to_markdown(flat, kind="flat") == expected
    assert to_markdown(flat, kind="flat", title=False) == expected

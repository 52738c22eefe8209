"""Transfer confusion matrices and MCC against seed 001's Tables 1, 3 and 4."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest
from hypothesis import given
from hypothesis import strategies as st
from numpy.testing import assert_allclose

from grasplens.analysis import AnalysisError, Confusion, confusion, mcc, precision, transfer_table
from grasplens.errors import GraspLensError

from .conftest import TABLE4, TARGETS, build_trials, cells


def test_mcc_of_table1_by_hand():
    # Table 1: TP=74 FN=113 FP=539 TN=2507.
    # numerator   = 74·2507 − 539·113 = 185518 − 60907 = 124611
    # denominator = sqrt((74+539)(74+113)(2507+539)(2507+113)) = sqrt(613·187·3046·2620)
    #             = sqrt(914814988120) = 956459.61...
    # MCC = 124611 / 956459.61 = 0.130284  (Table 4, corny / side / cball: 0.13)
    assert_allclose(mcc(tp=74, fn=113, fp=539, tn=2507), 0.1302836, atol=1e-7)
    # TP/(TP+FP) = 74/613: below the paper's "less than 20%" for (cball, corny, side).
    assert_allclose(precision(tp=74, fp=539), 74 / 613, rtol=1e-12)


def test_mcc_of_cup_side_pg70_by_hand():
    # 1568 81 / 175 1924: (1568·1924 − 175·81) / sqrt(1743·1649·2099·2005) = 3002657 / 3477943.3
    assert_allclose(mcc(1568, 81, 175, 1924), 0.8633428, atol=1e-7)


@pytest.mark.parametrize("cell", list(cells()), ids=lambda c: "-".join(map(str, c[:4])))
def test_every_table3_cell_gives_its_table4_value(cell):
    obj, target, gripper, preshape, (tp, fn, fp, tn) = cell
    columns = ["cpar", "cparsmall", "cball", "ccyl", "c0"]
    expected = TABLE4[(obj, target)].split()[columns.index(preshape)]
    value = mcc(tp, fn, fp, tn)
    assert ("-" if value is None else f"{value:.2f}") == expected


@pytest.mark.parametrize(
    ("counts", "why"),
    [
        ((0, 0, 1, 1495), "corny side cparsmall: nothing succeeded in the target (TP+FN=0)"),
        ((0, 1, 0, 1499), "corny side c0: nothing succeeded in the source (TP+FP=0)"),
        ((5, 3, 0, 0), "every hypothesis succeeded in the target (TN+FP=0)"),
        ((0, 0, 0, 0), "no hypotheses"),
    ],
)
def test_mcc_is_none_when_a_denominator_factor_is_zero(counts, why):
    assert mcc(*counts) is None, why
    assert Confusion(*counts).mcc is None


def test_precision_undefined_only_without_source_successes():
    assert precision(tp=0, fp=0) is None
    assert precision(tp=0, fp=1) == 0.0  # corny side cparsmall: defined, and 0


@pytest.mark.parametrize("bad", [-1, 1.5, True, "3", None, np.float64(2.0)])
def test_counts_must_be_non_negative_integers(bad):
    with pytest.raises(AnalysisError, match="non-negative integer"):
        mcc(1, 2, 3, bad)
    with pytest.raises(AnalysisError):
        precision(bad, 1)
    with pytest.raises(AnalysisError):
        Confusion(1, 2, bad, 4)
    assert issubclass(AnalysisError, GraspLensError)


def test_numpy_integer_counts_are_accepted():
    assert_allclose(mcc(np.int64(74), np.int32(113), 539, 2507), 0.1302836, atol=1e-7)


def test_confusion_value():
    c = Confusion(tp=74, fn=113, fp=539, tn=2507)
    assert c.n == 3233
    assert_allclose(c.mcc, 0.1302836, atol=1e-7)
    assert_allclose(c.precision, 74 / 613)
    np.testing.assert_array_equal(c.matrix(), [[74, 113], [539, 2507]])


@given(st.tuples(*[st.integers(0, 10_000)] * 4))
def test_mcc_bounded_and_symmetric(counts):
    tp, fn, fp, tn = counts
    value = mcc(tp, fn, fp, tn)
    if value is None:
        return
    assert -1 - 1e-12 <= value <= 1 + 1e-12
    # Swapping the roles of source and target transposes the matrix; MCC does not change.
    assert_allclose(mcc(tp, fp, fn, tn), value, atol=1e-12)


def test_perfect_and_inverse_transfer():
    assert mcc(10, 0, 0, 7) == 1.0
    assert mcc(0, 10, 7, 0) == -1.0


def test_confusion_recovers_table3_counts(paper_trials):
    frame = transfer_table(paper_trials, "free_float")
    assert sorted(frame["target"].unique()) == ["table:0", "table:1"]
    for obj, target, gripper, preshape, counts in cells():
        row = frame[
            (frame["object"] == obj)
            & (frame["target"] == TARGETS[target])
            & (frame["gripper"] == gripper)
            & (frame["preshape"] == preshape)
        ]
        assert len(row) == 1
        got = tuple(int(row[c].iloc[0]) for c in ("tp", "fn", "fp", "tn"))
        assert got == counts
    # Each target's own block is counted; the other target's block is a table collision there.
    assert (frame["n_dropped"] > 0).all()
    assert (
        frame["n"] + frame["n_dropped"]
        == frame.groupby(["object", "gripper", "preshape"])["n"].transform("sum")
    ).all()


def test_confusion_mcc_column_is_nan_where_undefined(paper_trials):
    frame = confusion(paper_trials, "free_float", "table:0")
    corny = frame[frame["object"] == "corny"].set_index("preshape")
    assert math.isnan(corny.loc["cparsmall", "mcc"])
    assert math.isnan(corny.loc["c0", "mcc"])
    assert math.isnan(corny.loc["c0", "precision"])
    assert corny.loc["cparsmall", "precision"] == 0.0
    assert_allclose(corny.loc["cball", "mcc"], 0.1302836, atol=1e-7)


def _trials(pairs, contexts=("free_float", "table:0")):
    """pairs: list of (source outcome, target outcome) for hypothesis ids 0, 1, ..."""
    rows = []
    for i, outcomes in enumerate(pairs):
        for context, outcome in zip(contexts, outcomes, strict=True):
            if outcome is not None:
                rows.append(
                    {
                        "hypothesis_id": i,
                        "object": "mug",
                        "gripper": "pg70",
                        "preshape": "c0",
                        "context": context,
                        "outcome": outcome,
                    }
                )
    return pd.DataFrame(rows)


def test_collisions_in_either_context_are_dropped():
    df = _trials(
        [
            ("success", "success"),  # TP
            ("success", "collision"),  # dropped: table collision in the target
            ("object_collision", "success"),  # dropped: object collision in the source
            ("collision", "collision"),  # dropped
            ("failure_missed", "success"),  # FN
            ("success", "failure_dropped"),  # FP
            ("failure_dropped", "failure_missed"),  # TN
            ("success", None),  # only tried in the source: unpaired
        ]
    )
    row = confusion(df, "free_float", "table:0").iloc[0]
    assert (row.tp, row.fn, row.fp, row.tn) == (1, 1, 1, 1)
    assert row.n_dropped == 3
    assert row.n_unpaired == 1
    assert row.n == 4


def test_sim_failure_counts_as_failure_or_is_dropped():
    df = _trials([("success", "sim_failure"), ("sim_failure", "success"), ("success", "success")])
    as_failure = confusion(df, "free_float", "table:0").iloc[0]
    assert (as_failure.tp, as_failure.fn, as_failure.fp, as_failure.tn) == (1, 1, 1, 0)
    assert as_failure.n_sim_failure == 2
    dropped = confusion(df, "free_float", "table:0", sim_failure="drop").iloc[0]
    assert (dropped.tp, dropped.fn, dropped.fp, dropped.tn) == (1, 0, 0, 0)
    assert dropped.n_sim_failure == 2


def test_group_without_pairs_still_appears_with_zero_counts():
    df = build_trials({("a", "g", "p", "table:0"): (1, 1, 1, 1)})
    lonely = pd.DataFrame(
        [{"hypothesis_id": 0, "object": "b", "gripper": "g", "preshape": "p",
          "context": "free_float", "outcome": "success"}]
    )  # fmt: skip
    frame = confusion(pd.concat([df, lonely]), "free_float", "table:0")
    b = frame[frame["object"] == "b"].iloc[0]
    assert (b.n, b.n_unpaired) == (0, 1)
    assert math.isnan(b.mcc)


def test_unknown_context_is_refused():
    df = _trials([("success", "success")])
    with pytest.raises(AnalysisError, match="'table:7' has no trials"):
        confusion(df, "free_float", "table:7")


def test_source_as_target_is_refused():
    df = _trials([("success", "success")])
    with pytest.raises(AnalysisError, match="is the source context"):
        transfer_table(df, "free_float", ["free_float"])


def test_single_context_has_nothing_to_transfer_to():
    df = _trials([("success",)], contexts=("free_float",))
    with pytest.raises(AnalysisError, match="only context 'free_float'"):
        transfer_table(df, "free_float")


def test_missing_columns_are_refused():
    df = _trials([("success", "success")]).drop(columns="preshape")
    with pytest.raises(AnalysisError, match="lacks column"):
        confusion(df, "free_float", "table:0")


def test_duplicated_trials_are_refused():
    df = _trials([("success", "success")])
    with pytest.raises(AnalysisError, match="duplicated"):
        confusion(pd.concat([df, df]), "free_float", "table:0")


def test_unknown_sim_failure_policy_is_refused():
    df = _trials([("success", "success")])
    with pytest.raises(AnalysisError, match="sim_failure='ignore'"):
        confusion(df, "free_float", "table:0", sim_failure="ignore")

"""AUC of analytic metrics against simulated outcomes, checked against Mann-Whitney by hand."""

from __future__ import annotations

import math
import re

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose

from grasplens.analysis import AnalysisError, auc, cross_context_auc, metric_auc


def test_auc_by_hand_with_a_tie():
    # successes 3, 2, 2 vs failures 1, 2: pairs (3,1) (3,2) (2,1) (2,1) win, (2,2) (2,2) tie.
    # AUC = (4 + 2 · 0.5) / (3 · 2) = 5/6
    assert_allclose(auc([3, 2, 2], [1, 2]), 5 / 6)


@settings(max_examples=30, deadline=None)
@given(
    st.lists(st.integers(0, 5), min_size=1, max_size=12),
    st.lists(st.integers(0, 5), min_size=1, max_size=12),
)
def test_auc_equals_the_pairwise_count(success, failure):
    pairs = [(s > f) + 0.5 * (s == f) for s in success for f in failure]
    assert_allclose(auc(success, failure), sum(pairs) / len(pairs), atol=1e-12)


@pytest.fixture
def scored():
    return pd.DataFrame(
        {
            "context": ["free_float"] * 6 + ["table:0"] * 4,
            "outcome": [
                "success", "success", "success", "failure_missed", "failure_dropped", "collision",
                "success", "success", "object_collision", "sim_failure",
            ],
            "epsilon": [3, 2, 2, 1, 2, 99, 0.5, np.nan, 7, 0.1],
            "isotropy": [1, 1, 1, 0, 0, 0, 1, 1, 0, 0],
        }
    )  # fmt: skip


def test_metric_auc_per_context(scored):
    out = metric_auc(scored, ["epsilon", "isotropy"], by="context").set_index(["context", "metric"])
    ff = out.loc[("free_float", "epsilon")]
    # The collision (epsilon 99) is left out: 3 successes vs 2 failures, the 5/6 example above.
    assert (ff.n, ff.n_success, ff.n_failure) == (5, 3, 2)
    assert_allclose(ff.auc, 5 / 6)
    assert ff.reason is None
    assert_allclose(out.loc[("free_float", "isotropy"), "auc"], 1.0)
    t0 = out.loc[("table:0", "epsilon")]
    # sim_failure counts as a failure by default; the NaN epsilon is left out of this metric.
    assert (t0.n_success, t0.n_failure, t0.n_nan) == (1, 1, 1)
    assert_allclose(t0.auc, 1.0)


def test_one_class_gives_nan_with_a_reason(scored):
    out = metric_auc(scored, ["epsilon"], by="context", sim_failure="drop")
    t0 = out.set_index("context").loc["table:0"]
    assert math.isnan(t0.auc)
    assert t0.reason == "only successes: AUC needs both classes"


def test_overall_and_several_keys(scored):
    overall = metric_auc(scored, "epsilon", by=None)
    assert len(overall) == 1 and overall.loc[0, "n"] == 7
    scored = scored.assign(object="mug")
    keyed = metric_auc(scored, ["epsilon"], by=["object", "context"])
    assert list(keyed.columns[:3]) == ["object", "context", "metric"]
    assert len(keyed) == 2


def test_missing_columns_are_refused(scored):
    with pytest.raises(AnalysisError, match="lacks column"):
        metric_auc(scored, ["gws_volume"])
    with pytest.raises(AnalysisError, match="lacks column"):
        metric_auc(scored, ["epsilon"], by="gripper")


def test_unknown_sim_failure_policy_is_refused(scored):
    with pytest.raises(AnalysisError, match="sim_failure"):
        metric_auc(scored, ["epsilon"], sim_failure="maybe")


def _cross_context_inputs():
    """One hypothesis of a ball tried in free_float and on the table: quality rows, trials."""
    keys = {"object": ["ball"], "gripper": ["pg70"], "preshape": ["default"], "hypothesis_id": [0]}
    quality = pd.DataFrame({**keys, "epsilon": [0.2]})
    trials = pd.DataFrame(
        {
            **{k: v * 2 for k, v in keys.items()},
            "context": ["free_float", "table:0"],
            "outcome": ["success", "failure_dropped"],
        }
    )
    return quality, trials


def test_cross_context_auc_names_the_metric_the_quality_table_lacks():
    quality, trials = _cross_context_inputs()
    with pytest.raises(
        AnalysisError, match=re.escape("quality table lacks column(s) ['isotropy']; expected [")
    ) as info:
        cross_context_auc(quality, trials, "free_float", ["epsilon", "isotropy"])
    assert "'hypothesis_id', 'epsilon', 'isotropy']" in str(info.value)


def test_cross_context_auc_from_a_context_without_trials_lists_the_contexts():
    quality, trials = _cross_context_inputs()
    with pytest.raises(
        AnalysisError,
        match=re.escape(
            "no trials in source context 'table:1'; contexts present: ['free_float', 'table:0']"
        ),
    ):
        cross_context_auc(quality, trials, "table:1", ["epsilon"])

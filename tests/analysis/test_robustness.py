"""Neighbourhood robustness from neighbourhood trials, against hand-computed values."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from grasplens.analysis import (
    neighbourhood_robustness,
    robustness_per_context,
    robustness_transfer,
)
from grasplens.errors import AnalysisError


def _trials(outcomes: dict[str, dict[int, list[str]]]) -> pd.DataFrame:
    rows = []
    for context, parents in outcomes.items():
        for parent, values in parents.items():
            for j, outcome in enumerate(values):
                rows.append(
                    {
                        "object": "mug",
                        "gripper": "parallel_jaw",
                        "preshape": "c0",
                        "context": context,
                        "hypothesis_id": parent * 4 + j,
                        "parent_id": parent,
                        "outcome": outcome,
                    }  # fmt: skip
                )
    return pd.DataFrame(rows)


S, F, C = "success", "failure_dropped", "object_collision"
TRIALS = _trials(
    {
        "free_float": {1: [S, S, S, F], 2: [S, F, F, F], 3: [S, S, C, C]},
        "table:0": {1: [S, F, F, F], 2: [F, F, F, F], 3: [C, C, C, C]},
    }
)


def test_robustness_is_successes_over_non_colliding_neighbours():
    rob = neighbourhood_robustness(TRIALS).set_index(["context", "parent_id"])
    assert rob.loc[("free_float", 1), "robustness"] == pytest.approx(3 / 4)
    assert rob.loc[("free_float", 2), "robustness"] == pytest.approx(1 / 4)
    assert rob.loc[("free_float", 3), "robustness"] == pytest.approx(2 / 2)
    assert rob.loc[("free_float", 3), "n_collision"] == 2
    assert np.isnan(rob.loc[("table:0", 3), "robustness"])  # every neighbour collided


def test_transfer_pairs_parents_defined_in_both_contexts():
    (row,) = robustness_transfer(neighbourhood_robustness(TRIALS), "free_float").itertuples()
    assert row.target == "table:0" and row.n_parents == 2  # parent 3 is undefined on the table
    assert row.mean_source == pytest.approx((3 / 4 + 1 / 4) / 2)
    assert row.mean_target == pytest.approx((1 / 4 + 0) / 2)
    assert row.mean_abs_change == pytest.approx((0.5 + 0.25) / 2)
    # Two points always lie on a line: the correlation is +1 (both decrease together).
    assert row.pearson == pytest.approx(1.0)


def test_not_a_neighbourhood_database_is_refused():
    with pytest.raises(AnalysisError, match="not a neighbourhood database"):
        neighbourhood_robustness(TRIALS.assign(parent_id=None))
    with pytest.raises(AnalysisError, match=r"lack column\(s\) \['parent_id'\]"):
        neighbourhood_robustness(TRIALS.drop(columns="parent_id"))


def test_unknown_source_context_is_refused():
    with pytest.raises(AnalysisError, match="source context 'table:9'"):
        robustness_transfer(neighbourhood_robustness(TRIALS), "table:9")


def test_per_context_mean_counts_only_parents_with_a_defined_robustness():
    per = robustness_per_context(neighbourhood_robustness(TRIALS))
    assert list(per.columns) == [
        "object", "gripper", "preshape", "context", "parents", "mean_robustness"
    ]  # fmt: skip
    assert list(per["context"]) == ["free_float", "table:0"]
    # free_float: parents 1, 2, 3 with 3/4, 1/4 and 2/2; table:0: parents 1, 2 with 1/4 and 0
    # (parent 3 collided everywhere there and is not counted).
    assert list(per["parents"]) == [3, 2]
    assert per["mean_robustness"].tolist() == pytest.approx([(3 / 4 + 1 / 4 + 1) / 3, 1 / 8])


def test_per_context_of_a_context_where_every_neighbour_collided_has_no_parents():
    only_collisions = _trials({"table:0": {1: [C, C], 2: [C, C, C]}})
    (row,) = robustness_per_context(neighbourhood_robustness(only_collisions)).itertuples()
    assert row.context == "table:0" and row.parents == 0 and np.isnan(row.mean_robustness)


def test_per_context_needs_the_robustness_table():
    with pytest.raises(AnalysisError, match=r"lacks column\(s\) \['robustness'\]"):
        robustness_per_context(TRIALS)

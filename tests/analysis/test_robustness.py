"""Neighbourhood robustness from neighbourhood trials, against hand-computed values."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from grasplens.analysis import neighbourhood_robustness, robustness_transfer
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

"""Seed 003's study: the network and two baselines on one split, scored alike; the best
settings ranked over the paper's ranges."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest
from sklearn.metrics import brier_score_loss, roc_auc_score

from grasplens.errors import LearnError
from grasplens.learn.fnn import FNNClassifier
from grasplens.learn.fnn_data import FNN_FEATURES, OBJECT_TYPES, synthetic_fnn_table
from grasplens.learn.fnn_study import (
    DEFAULT_GRID,
    STUDY_MODELS,
    FnnStudy,
    SettingsGrid,
    best_settings,
    run_study,
)

SMALL_GRID = SettingsGrid(x=(-1.5, -1.1, -0.8), y=(-1.5, -0.5), force=(1.0, 5.0, 10.0),
                          angle=(0.0, 1.5, 3.0))  # fmt: skip


@pytest.fixture(scope="module")
def table() -> pd.DataFrame:
    return synthetic_fnn_table(1000, seed=6)


@pytest.fixture(scope="module")
def study(table, torch) -> FnnStudy:
    return run_study(table, seed=0, epochs=30)


def test_the_three_models_are_scored_on_the_same_test_rows(table, study) -> None:
    assert list(study.scores.index) == list(STUDY_MODELS)
    assert list(study.scores.columns) == ["accuracy", "mse", "auc"]
    assert (len(study.train_index), len(study.test_index)) == (700, 300)
    assert not set(study.train_index) & set(study.test_index)
    y = study.test["success"].to_numpy()
    for name in STUDY_MODELS:
        p = study.test[f"p_{name}"].to_numpy()
        assert study.scores.loc[name, "mse"] == pytest.approx(brier_score_loss(y, p))
        assert study.scores.loc[name, "auc"] == pytest.approx(roc_auc_score(y, p))
        assert study.scores.loc[name, "accuracy"] == pytest.approx(np.mean((p >= 0.5) == y))
        assert study.scores.loc[name, "auc"] > 0.75  # each learns the synthetic truth
    truth_mse = brier_score_loss(y, study.test["truth"])
    assert study.scores.loc["fnn", "mse"] < truth_mse + 0.03


def test_the_test_rows_are_the_tables_rows(table, study) -> None:
    rows = table.iloc[study.test_index]
    np.testing.assert_array_equal(study.test["x"].to_numpy(), rows["x"].to_numpy())
    np.testing.assert_array_equal(study.test["truth"].to_numpy(), rows["truth"].to_numpy())


def test_calibration_curves_and_history_are_plain_data(study) -> None:
    for name in STUDY_MODELS:
        curve = study.calibration[name]
        assert list(curve.columns) == ["mean_predicted", "fraction_positive"]
        assert 2 <= len(curve) <= 10
        assert curve["mean_predicted"].between(0, 1).all()
        assert curve["mean_predicted"].is_monotonic_increasing
    assert len(study.history["train_loss"]) == len(study.history["val_loss"]) == 30
    json.dumps(study.to_dict())  # the numbers are JSON-ready


def test_the_same_seed_gives_the_same_study(table, study) -> None:
    again = run_study(table, seed=0, epochs=30)
    pd.testing.assert_frame_equal(again.scores, study.scores, check_exact=True)
    pd.testing.assert_frame_equal(again.best, study.best, check_exact=True)


def test_every_model_predicts_on_a_grid_frame(study) -> None:
    grid = SMALL_GRID.frame((0, 3))
    assert list(grid.columns) == list(FNN_FEATURES) and len(grid) == 3 * 2 * 3 * 3 * 2
    for model in study.models.values():
        p = model.predict_proba(grid)
        assert p.shape == (len(grid), 2)


def test_best_settings_ranks_the_grid_by_predicted_success(study) -> None:
    best = best_settings(study.fnn, "handle_smooth", n=5, grid=SMALL_GRID, distinct=())
    assert list(best.columns) == ["x", "y", "probability", "angle", "force", "object_type",
                                  "type_name"]  # fmt: skip
    assert len(best) == 5 and best["probability"].is_monotonic_decreasing
    assert (best["object_type"] == 0).all() and (best["type_name"] == "handle_smooth").all()
    grid = SMALL_GRID.frame((0,))
    assert best["probability"].iloc[0] == pytest.approx(study.fnn.predict_proba(grid)[:, 1].max())
    assert best["force"].dtype == np.int64
    # the synthetic truth favours high force and a horizontal grasp; so does the network
    assert best["force"].iloc[0] == 10 and best["angle"].iloc[0] == 0.0


def test_best_settings_lists_the_best_of_each_type_and_force_level(study) -> None:
    best = best_settings(study.fnn, grid=SMALL_GRID, n=1000)
    # one row per (type, force level) of the grid, each the best of its settings
    assert len(best) == 4 * len(SMALL_GRID.force)
    assert not best.duplicated(["object_type", "force"]).any()
    grid = SMALL_GRID.frame((0, 1, 2, 3))
    grid["p"] = study.fnn.predict_proba(grid)[:, 1]
    expected = grid.groupby(["object_type", "force"])["p"].max()
    for row in best.itertuples():
        assert row.probability == pytest.approx(expected[(row.object_type, float(row.force))])
    assert best["probability"].is_monotonic_decreasing


def test_the_default_grid_spans_the_range_the_network_was_trained_on(study, table) -> None:
    fnn = study.fnn
    grid = SettingsGrid.for_model(fnn)
    assert (min(grid.x), max(grid.x)) == pytest.approx((fnn.feature_low_[0], fnn.feature_high_[0]))
    assert (min(grid.angle), max(grid.angle)) == pytest.approx(
        (fnn.feature_low_[3], fnn.feature_high_[3]), abs=1e-6
    )
    assert len(grid.x) == 15 and len(grid.y) == 21 and len(grid.angle) == 31
    assert grid.force == tuple(float(f) for f in range(1, 11))  # whole levels 1..10
    # a baseline pipeline records no range: the paper's
    assert SettingsGrid.for_model(study.models["logistic"]) == DEFAULT_GRID
    # a network trained in other units (newtons) gets ten forces over its own range
    own = FNNClassifier(epochs=2, random_state=0)
    own.fit(table.assign(force=table["force"] * 2.5 + 0.5)[list(FNN_FEATURES)], table["success"])
    forces = SettingsGrid.for_model(own).force
    assert len(forces) == 10
    assert (forces[0], forces[-1]) == pytest.approx((3.0, 25.5))


def test_best_settings_names_an_unknown_distinct_column(study) -> None:
    with pytest.raises(LearnError, match=r"distinct = \('speed',\) names \['speed'\]; expected"):
        best_settings(study.fnn, grid=SMALL_GRID, distinct=("speed",))


def test_best_settings_over_all_types_and_the_studys_table(study) -> None:
    assert len(study.best) == 10
    assert set(study.best["type_name"]) <= set(OBJECT_TYPES)
    every = best_settings(study.fnn, grid=SMALL_GRID, n=1000)
    assert set(every["object_type"]) == {0, 1, 2, 3}


@pytest.mark.parametrize("n", [0, 2.5])
def test_best_settings_needs_a_positive_n(study, n) -> None:
    with pytest.raises(LearnError, match=f"n = {n}; expected an integer >= 1"):
        best_settings(study.fnn, n=n, grid=SMALL_GRID)


def test_best_settings_names_a_wrong_type(study) -> None:
    with pytest.raises(LearnError, match="object type 'mug' is not a code 0..3 or a name"):
        best_settings(study.fnn, "mug", grid=SMALL_GRID)


def test_a_table_too_small_to_split_is_refused(table) -> None:
    with pytest.raises(LearnError, match="need at least 2 successes and 2 failures"):
        run_study(table.head(3), epochs=1)


def test_best_settings_reports_progress_over_the_whole_grid(study) -> None:
    calls = []
    top = best_settings(study.fnn, 0, n=3, progress=lambda d, t: calls.append((d, t)))
    total = 15 * 21 * 10 * 31  # one object type
    assert calls[-1] == (total, total) and len(calls) == -(-total // 25_000)
    assert [d for d, _ in calls] == sorted(d for d, _ in calls)
    assert top.equals(best_settings(study.fnn, 0, n=3))  # chunks predict as one batch

"""Train/test evaluation: stratified split, AUC, confusion layout, JSON and figures."""

from __future__ import annotations

import json
import re

import numpy as np
import pandas as pd
import pytest
from sklearn.metrics import confusion_matrix

from grasplens.errors import LearnError
from grasplens.learn.evaluation import train_and_evaluate
from grasplens.learn.plots import confusion_figure, roc_figure


def separable_table(n: int = 60, seed: int = 0) -> pd.DataFrame:
    rng = np.random.default_rng(seed)
    success = np.arange(n) % 3 != 0  # 2 : 1, like seed 000's 54 : 28
    q1 = np.where(success, rng.uniform(0.6, 1.0, n), rng.uniform(0.0, 0.4, n))
    q2 = np.where(success, rng.uniform(0.55, 1.0, n), rng.uniform(0.0, 0.45, n))
    q3 = rng.uniform(0.0, 1.0, n)
    outcome = np.where(success, "success", "slip")
    return pd.DataFrame({"q1": q1, "q2": q2, "q3": q3, "outcome": outcome})


@pytest.fixture(scope="module")
def result():
    return train_and_evaluate(separable_table(), features=("q1", "q2"), random_state=0)


def test_separable_data_gives_auc_one_and_sklearn_confusion(result):
    df = separable_table()
    y = (df["outcome"] == "success").astype(int)
    X_test = df.loc[result.test_index, ["q1", "q2"]]
    for name, ev in result.evaluations.items():
        assert ev.auc == pytest.approx(1.0), name
        expected = confusion_matrix(y[result.test_index], result.models[name].predict(X_test))
        np.testing.assert_array_equal(ev.confusion, expected)
        np.testing.assert_array_equal(ev.confusion_table, expected.T)
        assert ev.accuracy == pytest.approx(np.trace(expected) / expected.sum())


def test_split_is_stratified_and_held_out(result):
    df = separable_table()
    assert len(result.test_index) == 18  # 30 % of 60
    assert set(result.test_index).isdisjoint(result.train_index)
    test_success = (df.loc[result.test_index, "outcome"] == "success").mean()
    assert test_success == pytest.approx(2 / 3, abs=0.05)


def test_label_column_wins_over_outcome():
    df = separable_table()
    df["label"] = 1 - (df["outcome"] == "success").astype(int)  # inverted on purpose
    flipped = train_and_evaluate(df, models=("dt",))
    assert flipped.class_counts == {"unsuccessful": 40, "successful": 20}


def test_same_seed_gives_the_same_numbers(result):
    again = train_and_evaluate(separable_table(), features=("q1", "q2"), random_state=0)
    assert again.to_json() == result.to_json()


def test_to_json_holds_the_numbers_and_both_layouts(result):
    data = json.loads(result.to_json())
    threshold = data["models"]["threshold"]
    assert threshold["confusion_actual_rows"] == result.evaluations["threshold"].confusion.tolist()
    assert (
        threshold["confusion_predicted_rows"]
        == np.transpose(threshold["confusion_actual_rows"]).tolist()
    )
    assert set(data["models"]) == {"threshold", "svc", "rf", "dt"}
    assert data["n_test"] == 18 and data["features"] == ["q1", "q2"]


def test_figures_show_every_model(result):
    fig = roc_figure(result)
    labels = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    assert len(labels) == 5 and any("AUC = 1.00" in s for s in labels)
    table = confusion_figure(result, "threshold")
    counts = sorted(int(t.get_text()) for t in table.axes[0].texts)
    assert counts == sorted(result.evaluations["threshold"].confusion.ravel().tolist())
    assert table.axes[0].get_ylabel() == "Predicted class"


def test_confusion_figure_unknown_model_raises(result):
    with pytest.raises(LearnError, match="'knn'"):
        confusion_figure(result, "knn")


def test_one_class_raises_learn_error():
    df = separable_table()
    df["outcome"] = "success"
    with pytest.raises(LearnError, match="at least 5 successful and 5 unsuccessful"):
        train_and_evaluate(df)


def test_too_few_rows_raises_learn_error():
    with pytest.raises(LearnError, match="at least"):
        train_and_evaluate(separable_table(n=9))


def test_missing_feature_raises_learn_error():
    with pytest.raises(LearnError, match=r"\['q4'\]"):
        train_and_evaluate(separable_table(), features=("q1", "q4"))


def test_missing_label_raises_learn_error():
    with pytest.raises(LearnError, match="no label column"):
        train_and_evaluate(separable_table().drop(columns="outcome"))


def test_bad_label_values_raise_learn_error():
    df = separable_table()
    df["label"] = 2
    with pytest.raises(LearnError, match="0 \\(failure\\) or 1"):
        train_and_evaluate(df)


def test_bad_test_size_raises_learn_error():
    with pytest.raises(LearnError, match="test_size"):
        train_and_evaluate(separable_table(), test_size=1.5)


def test_non_finite_rows_are_dropped_and_counted():
    df = separable_table()
    df.loc[0, "q1"] = np.nan
    assert train_and_evaluate(df, models=("threshold",)).n_dropped == 1


def test_empty_features_or_models_say_what_to_name():
    with pytest.raises(LearnError, match=re.escape("features is empty; name at least one")):
        train_and_evaluate(separable_table(), features=())
    with pytest.raises(
        LearnError, match=re.escape("models is empty; choose from ('threshold', 'svc', 'rf', 'dt')")
    ):
        train_and_evaluate(separable_table(), models=())


@pytest.mark.parametrize(
    ("test_size", "message"),
    [
        # 10 rows: 1 held out cannot hold both classes; 9 held out leave 1 to train on.
        (0.1, "cannot split 10 rows {'unsuccessful': 5, 'successful': 5} with test_size=0.1: "),
        (0.9, "cannot split 10 rows {'unsuccessful': 5, 'successful': 5} with test_size=0.9: "),
        # 3 rows to train on leave at most 2 of one class, fewer than the SVC's 3 folds.
        (0.7, "test_size=0.7 leaves 1 of a class for training and classes [0, 1] for testing"),
    ],
)
def test_a_test_size_the_smallest_table_cannot_split_suggests_a_fix(test_size, message):
    df = separable_table(n=15).iloc[[*range(0, 15, 3), 1, 2, 4, 5, 7]]  # 5 of each class
    with pytest.raises(LearnError, match=re.escape(message) + ".*test_size nearer 0.3"):
        train_and_evaluate(df, models=("dt",), test_size=test_size)


@pytest.mark.filterwarnings("ignore:overflow encountered in cast:RuntimeWarning")
def test_a_model_that_cannot_fit_the_values_is_named():
    df = separable_table(n=30)
    df["q1"] *= 1e300  # finite in float64, too large for the trees' float32
    with pytest.raises(
        LearnError,
        match=re.escape("model 'dt' failed to fit on 21 rows of ['q1', 'q2']: ")
        + ".*too large for dtype\\('float32'\\)",
    ):
        train_and_evaluate(df, models=("dt",))


def test_roc_curves_draw_the_area_their_auc_measures():
    """Each curve is the polyline through its ROC points: its trapezoid area is the legend's AUC
    (a step plot draws less, e.g. a decision tree's 3 points under the chance line)."""
    noisy = separable_table(n=90, seed=4)
    rng = np.random.default_rng(4)
    noisy["q1"] = np.clip(noisy["q1"] + rng.normal(0.0, 0.35, len(noisy)), 0.0, 1.0)
    noisy["q2"] = np.clip(noisy["q2"] + rng.normal(0.0, 0.35, len(noisy)), 0.0, 1.0)
    result = train_and_evaluate(noisy, features=("q1", "q2"), random_state=0)
    ax = roc_figure(result).axes[0]
    lines = ax.get_lines()[: len(result.evaluations)]
    for line, ev in zip(lines, result.evaluations.values(), strict=True):
        assert line.get_drawstyle() == "default"
        x, y = np.asarray(line.get_xdata(), float), np.asarray(line.get_ydata(), float)
        area = float(np.sum(np.diff(x) * (y[1:] + y[:-1]) / 2.0))
        assert area == pytest.approx(ev.auc, abs=1e-9)
    assert any(ev.auc < 0.99 for ev in result.evaluations.values())  # not all trivially 1

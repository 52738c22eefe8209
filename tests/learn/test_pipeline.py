"""Training tables read from CSV/Parquet files: the errors that name the file or the column."""

from __future__ import annotations

import re

import pandas as pd
import pytest

from grasplens.errors import LearnError
from grasplens.learn.pipeline import training_table


@pytest.mark.parametrize("name", ["metrics.parquet", "metrics.csv"])
def test_a_table_that_cannot_be_parsed_names_the_file(name, tmp_path):
    path = tmp_path / name
    if name.endswith(".parquet"):
        path.write_bytes(b"not a parquet file")
    else:
        path.mkdir()  # a folder where the table should be
    with pytest.raises(LearnError, match=re.escape(f"cannot read table '{path}': ")):
        training_table([path], ["q1"])


def test_a_table_without_outcomes_says_which_column_to_add(tmp_path):
    path = tmp_path / "metrics.csv"
    pd.DataFrame({"q1": [0.1, 0.2]}).to_csv(path, index=False)
    with pytest.raises(
        LearnError,
        match=re.escape(f"table '{path}' has no 'label' or 'outcome' column; expected the outcome"),
    ):
        training_table([path], ["q1"])


def test_a_missing_feature_lists_the_metric_columns_there_are(tmp_path):
    path = tmp_path / "metrics.csv"
    pd.DataFrame({"q1": [0.1, 0.2], "q2": [0.3, 0.4], "label": [1, 0]}).to_csv(path, index=False)
    with pytest.raises(
        LearnError,
        match=re.escape(
            "feature column(s) ['q3'] not in the training data; available: ['q1', 'q2']"
        ),
    ):
        training_table([path], ["q1", "q3"])


def test_an_evaluation_that_cannot_be_written_names_the_file(tmp_path):
    from grasplens.learn.pipeline import train_to_folder

    path = tmp_path / "metrics.csv"
    rows = 40
    pd.DataFrame(
        {"q1": [i / rows for i in range(rows)], "label": [int(i >= rows // 2) for i in range(rows)]}
    ).to_csv(path, index=False)
    out = tmp_path / "models"
    (out / "evaluation.json").mkdir(parents=True)  # a folder where the file should go
    (out / "evaluation.json" / "keep").write_text("")
    target = out / "evaluation.json"
    with pytest.raises(LearnError, match=re.escape(f"cannot write '{target}': ")):
        train_to_folder(training_table([path], ["q1"]), ["q1"], ["threshold"], out)
    assert (out / "threshold.json").is_file() and (out / "roc.png").is_file()
    assert not [p for p in out.iterdir() if p.name.startswith(".tmp-")]


def test_training_reports_progress_after_each_fit_save_and_plot(tmp_path):
    import numpy as np

    from grasplens.learn.pipeline import train_to_folder

    rng = np.random.default_rng(0)
    table = pd.DataFrame({"q1": rng.random(60), "q2": rng.random(60)})
    table["label"] = (table.q1 + table.q2 + rng.normal(0, 0.3, 60) > 1).astype(int)
    calls = []
    train_to_folder(table, ["q1", "q2"], ["threshold", "dt"], tmp_path / "m",
                    progress=lambda done, total: calls.append((done, total)))  # fmt: skip
    assert calls == [(k, 6) for k in range(7)]  # 2 fits, 2 saves, 2 plots


def test_a_label_that_is_no_outcome_names_the_row_and_value(tmp_path):
    path = tmp_path / "t.csv"
    pd.DataFrame({"q1": [0.1, 0.2, 0.3], "label": ["success", "yes", "failure"]}).to_csv(
        path, index=False
    )
    with pytest.raises(LearnError, match=r"row 1 has label 'yes'; expected 1/true/success or"):
        training_table([path], ["q1"])
    pd.DataFrame({"q1": [0.1, 0.2, 0.3], "label": [" Success", None, "0"]}).to_csv(
        path, index=False
    )
    assert training_table([path], ["q1"])["label"].tolist()[::2] == [1.0, 0.0]

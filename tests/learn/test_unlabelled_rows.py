"""``grasplens train`` on a metrics table with unlabelled rows (an annotation entry that
``grasplens metrics`` kept with an error and no label): those rows are skipped with one warning
line naming them, and the models are trained on the rest (issue 15)."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd

from grasplens.cli import main
from grasplens.learn.pipeline import drop_unlabelled


def metrics_table(n: int = 40) -> pd.DataFrame:
    """What ``grasplens metrics --out m.csv`` writes: id, label, q1, q2 and an error column;
    two entries could not be measured (label and metrics NaN)."""
    rng = np.random.default_rng(0)
    label = np.arange(n) % 2
    table = pd.DataFrame(
        {
            "id": [f"photo{i:02d}" for i in range(n)],
            "label": label.astype(float),
            "q1": label + rng.normal(0, 0.3, n),
            "q2": rng.normal(0, 1, n),
            "error": None,
        }
    )
    bad = [i for i in (3, 17) if i < n]
    table.loc[bad, ["label", "q1", "q2"]] = np.nan
    table.loc[bad, "error"] = "entry: field 'contacts': expected 3 points"
    return table


def test_train_skips_unlabelled_rows_with_one_line_naming_them(capsys, tmp_path):
    path = tmp_path / "metrics.csv"
    metrics_table().to_csv(path, index=False)
    capsys.readouterr()
    code = main(["train", str(path), "--features", "q1,q2", "--model", "threshold",
                 "--out", str(tmp_path / "m"), "--json"])  # fmt: skip
    captured = capsys.readouterr()
    assert code == 0, captured.err
    warnings = [line for line in captured.err.splitlines() if line.startswith("warning:")]
    assert len(warnings) == 1, captured.err
    assert "2 row(s) without a label" in warnings[0]
    assert "metrics.csv/photo03" in warnings[0] and "metrics.csv/photo17" in warnings[0]
    assert "trained on the other 38" in warnings[0]
    evaluation = json.loads(captured.out)
    assert sum(evaluation["class_counts"].values()) == 38


def test_a_table_without_unlabelled_rows_trains_silently(capsys, tmp_path):
    path = tmp_path / "metrics.csv"
    metrics_table().dropna(subset=["label"]).to_csv(path, index=False)
    capsys.readouterr()
    code = main(["train", str(path), "--model", "threshold", "--out", str(tmp_path / "m")])
    assert code == 0
    assert "warning" not in capsys.readouterr().err


def test_drop_unlabelled_keeps_the_labelled_rows_in_order():
    table = metrics_table(8).set_index("id")
    kept, skipped = drop_unlabelled(table)
    assert skipped == ["photo03"]
    assert kept.index.tolist() == [i for i in table.index if i != "photo03"]
    same, none = drop_unlabelled(table.drop(columns="label"))
    assert none == [] and same is not None and len(same) == 8

"""``grasplens metrics``, ``train`` and ``explain``: failures that measured nothing, limits,
output folders and checks made before any data is read (issue 22)."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from grasplens.cli import main
from tests.cli_run import run


def _annotations(path, n, far=False):
    import cv2

    assert cv2.imwrite(str(path.parent / "img.png"), np.zeros((240, 320), dtype=np.uint8))
    entries = [{"id": f"e{i}", "image": "img.png", "contacts": [[100, 100], [200, 100], [150, 180]],
                "contour": [[90, 90], [210, 90], [150 if not far else 5320, 190]],
                "label": "success" if i % 2 else "failure"} for i in range(n)]  # fmt: skip
    path.write_text(json.dumps({"entries": entries}))
    return path


def test_metrics_that_measured_nothing_fails_in_one_line_and_writes_nothing(capsys, tmp_path):
    path = _annotations(tmp_path / "a.json", 3, far=True)
    code, out, err = run(capsys, ["metrics", str(path), "--out", str(tmp_path / "o"),
                                  "--no-progress"])  # fmt: skip
    assert code == 1 and out == ""
    assert err.count("\n") == 1 and err.startswith(f"error: 0 of 3 entries of '{path}' measured")
    assert "entry 0 ('e0'): field 'contour[2]': point [5320, 190] lies 5,001 px outside" in err
    assert "320 x 240 px image" in err and "(and 2 more entries refused)" in err
    assert not (tmp_path / "o").exists()


def test_metrics_of_an_empty_file_fails(capsys, tmp_path):
    path = tmp_path / "a.json"
    path.write_text('{"entries": []}')
    code, _, err = run(capsys, ["metrics", str(path), "--no-progress"])
    assert code == 1 and "has no entries" in err


def test_metrics_out_folder_gets_metrics_csv_and_the_table_says_n_a(capsys, tmp_path):
    path = _annotations(tmp_path / "a.json", 2)
    doc = json.loads(path.read_text())
    doc["entries"].append({"id": "bad", "image": "img.png", "contacts": [], "contour": []})
    path.write_text(json.dumps(doc))
    code, out, err = run(capsys, ["metrics", str(path), "--out", str(tmp_path / "o"),
                                  "--no-progress"])  # fmt: skip
    assert code == 0, err
    rows = pd.read_csv(tmp_path / "o" / "metrics.csv")
    assert rows["q1"].notna().tolist() == [True, True, False]
    bad_line = next(line for line in out.splitlines() if line.startswith("bad"))
    assert bad_line.split()[1:] == ["n/a"] * 5  # label, q1, q2, q3, n_contacts
    assert "2 of 3 entries measured -> " in err


def test_metrics_refuses_more_entries_than_max_entries(capsys, tmp_path):
    path = _annotations(tmp_path / "a.json", 5)
    code, _, err = run(capsys, ["metrics", str(path), "--max-entries", "4", "--no-progress"])
    assert code == 1 and "has 5 entries; expected at most 4" in err
    assert run(capsys, ["metrics", str(path), "--max-entries", "5", "--no-progress"])[0] == 0


def test_the_cli_limit_of_entries_is_the_librarys() -> None:
    from grasplens.cli.learn import MAX_ENTRIES
    from grasplens.quality.annotation_schema import MAX_ENTRIES as LIBRARY

    assert MAX_ENTRIES == LIBRARY


@pytest.fixture(scope="module")
def table(tmp_path_factory):
    rng = np.random.default_rng(0)
    frame = pd.DataFrame({"q1": rng.random(80), "q2": rng.random(80)})
    frame["label"] = (frame.q1 + frame.q2 + rng.normal(0, 0.3, 80) > 1).astype(int)
    path = tmp_path_factory.mktemp("learn") / "t.csv"
    frame.to_csv(path, index=False)
    return path


def test_train_refuses_an_unknown_model_before_reading_any_source(capsys, tmp_path):
    code, _, err = run(capsys, ["train", str(tmp_path / "absent.csv"), "--model", "svc,knn",
                                "--out", str(tmp_path / "m")])  # fmt: skip
    assert code == 2 and "unknown model 'knn'" in err and "absent" not in err
    assert not (tmp_path / "m").exists()


def test_explain_refuses_features_the_model_was_not_trained_on(capsys, table, tmp_path):
    models = tmp_path / "m"
    assert main(["train", str(table), "--model", "threshold", "--out", str(models),
                 "--no-progress"]) == 0  # fmt: skip
    code, _, err = run(capsys, ["explain", str(table), "--model", str(models / "threshold.json"),
                                "--features", "q2,q1", "--all-failures",
                                "--out", str(tmp_path / "why")])  # fmt: skip
    assert code == 2 and "'q2,q1' differs from the columns" in err and "(q1,q2)" in err
    assert not (tmp_path / "why").exists()

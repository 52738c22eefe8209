"""``grasplens train-fnn``, ``predict`` and ``best``: a round trip on a small table, help with
examples, one-line errors, and no torch for the other commands."""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from grasplens.cli import main
from grasplens.cli.fnn import FIGURES_DIR, REPORT_HTML, SCORES_CSV, SCORES_JSON, TYPE_HELP
from grasplens.errors import GraspLensWarning
from grasplens.learn.fnn_data import OBJECT_TYPES, synthetic_fnn_table
from grasplens.learn.fnn_files import MODEL_JSON, MODEL_PT, load_fnn
from tests.cli_run import run

SETTING = ["--x", "-1.0", "--y", "-0.9", "--force", "8", "--angle", "0.5"]


def run_error(capsys, argv: list[str]) -> str:
    code, _, err = run(capsys, argv)
    assert code != 0
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), err
    return lines[0]


@pytest.fixture(scope="module")
def data_csv(tmp_path_factory, torch) -> Path:
    path = tmp_path_factory.mktemp("fnn") / "trials.csv"
    synthetic_fnn_table(400, seed=7).to_csv(path, index=False)
    return path


@pytest.fixture(scope="module")
def model_dir(data_csv) -> Path:
    out = data_csv.parent / "model"
    assert (
        main(["train-fnn", str(data_csv), "--out", str(out), "--epochs", "20", "--no-progress"])
        == 0
    )
    return out


@pytest.mark.parametrize("command", ["train-fnn", "predict", "best"])
def test_help_has_examples(capsys, command) -> None:
    code, out, _ = run(capsys, [command, "--help"])
    assert code == 0 and "Examples:" in out and f"grasplens {command} " in out


def test_the_type_help_names_the_libraries_types() -> None:
    assert TYPE_HELP == ", ".join(f"{i} {name}" for i, name in enumerate(OBJECT_TYPES))


def test_train_fnn_writes_the_model_and_prints_the_three_models(capsys, data_csv, tmp_path) -> None:
    out = tmp_path / "m"
    code, stdout, err = run(capsys, ["train-fnn", str(data_csv), "--out", str(out), "--epochs",
                                     "5", "--seed", "2", "--batch-size", "32"])  # fmt: skip
    assert code == 0
    for name in ("fnn", "logistic", "gradient_boosting"):
        assert name in stdout
    assert "280 training rows, 120 test rows" in stdout and "0.892" in stdout
    assert "5/5" in err and "epochs/s" in err  # the progress bar over epochs
    written = {MODEL_PT, MODEL_JSON, SCORES_JSON, SCORES_CSV, REPORT_HTML, FIGURES_DIR}
    assert {p.name for p in out.iterdir()} == written
    # The report opens with the three models' table and embeds the pictures, also kept as PNGs.
    html = (out / REPORT_HTML).read_text(encoding="utf-8")
    assert "Gradient boosting" in html and html.count("data:image/png;base64,") >= 6
    assert {p.suffix for p in (out / FIGURES_DIR).iterdir()} == {".png"}
    scores = pd.read_csv(out / SCORES_CSV, index_col="model")
    assert list(scores.index) == ["fnn", "logistic", "gradient_boosting"]
    document = json.loads((out / SCORES_JSON).read_text())
    assert document["settings"]["epochs"] == 5 and document["settings"]["batch_size"] == 32
    assert len(load_fnn(out).history_["train_loss"]) == 5


def test_train_fnn_json(capsys, data_csv, tmp_path) -> None:
    code, stdout, _ = run(capsys, ["train-fnn", str(data_csv), "--out", str(tmp_path / "m"),
                                   "--epochs", "2", "--no-progress", "--json"])  # fmt: skip
    assert code == 0 and set(json.loads(stdout)["scores"]) == {
        "fnn",
        "logistic",
        "gradient_boosting",
    }


def test_predict_one_setting_by_name_or_code_equals_the_model(capsys, model_dir) -> None:
    code, by_name, _ = run(capsys, ["predict", str(model_dir), *SETTING, "--type", "handle_rough"])
    assert code == 0
    _, by_code, _ = run(capsys, ["predict", str(model_dir), *SETTING, "--type", "1"])
    assert by_name == by_code
    row = pd.DataFrame([{"x": -1.0, "y": -0.9, "force": 8.0, "angle": 0.5, "object_type": 1}])
    assert float(by_name) == pytest.approx(load_fnn(model_dir).predict_proba(row)[0, 1], abs=1e-4)


def test_predict_outside_the_training_data_warns_that_it_extrapolates(capsys, model_dir):
    model = load_fnn(model_dir)
    argv = ["predict", str(model_dir), "--x", "0.3", "--y", "-0.9", "--force", "8", "--angle",
            "0.5", "--type", "0"]  # fmt: skip
    code, stdout, err = run(capsys, argv)
    assert code == 0 and 0.0 <= float(stdout) <= 1.0
    low, high = model.feature_low_[0], model.feature_high_[0]
    assert f"extrapolates: x = 0.3 (trained on {low:g} .. {high:g})" in err
    _, _, err = run(capsys, ["predict", str(model_dir), *SETTING, "--type", "0"])
    assert "extrapolates" not in err


def test_predict_a_csv_batch(capsys, model_dir, data_csv, tmp_path) -> None:
    out = tmp_path / "predicted.csv"
    code, _, err = run(
        capsys, ["predict", str(model_dir), "--csv", str(data_csv), "--out", str(out)]
    )
    assert code == 0 and "400 predictions" in err
    predicted = pd.read_csv(out)
    table = pd.read_csv(data_csv)
    expected = load_fnn(model_dir).predict_proba(table)[:, 1]
    np.testing.assert_allclose(predicted["probability"], expected, rtol=1e-12)
    code, stdout, _ = run(capsys, ["predict", str(model_dir), "--csv", str(data_csv)])
    assert code == 0 and stdout.splitlines()[0].endswith(",probability")
    assert len(stdout.splitlines()) == 401


def test_best_lists_the_top_settings(capsys, model_dir) -> None:
    argv = ["best", str(model_dir), "--type", "no_handle_rough", "--n-settings", "3",
            "--no-progress"]  # fmt: skip
    code, stdout, err = run(capsys, argv)
    assert code == 0 and err == ""
    lines = stdout.strip().splitlines()
    assert len(lines) == 4 and "probability" in lines[0]
    assert all("no_handle_rough" in line for line in lines[1:])
    code, stdout, _ = run(capsys, ["best", str(model_dir), "--json"])
    rows = json.loads(stdout)
    assert len(rows) == 10 and rows[0]["probability"] >= rows[-1]["probability"]


@pytest.mark.parametrize(
    "argv, expected",
    [
        (["predict", "{model}", *SETTING], "missing --type"),
        (["predict", "{model}", "--x", "-1.0"], "missing --y, --force, --angle, --type"),
        (["predict", "{model}", *SETTING, "--type", "mug"], "object type 'mug' is not a code"),
        (["predict", "{model}", "--csv", "{data}", "--x", "-1.0"], "give --csv or the single"),
        (["predict", "{model}", *SETTING, "--type", "0", "--out", "o.csv"],
         "--out goes with --csv"),
        (["predict", "{missing}", *SETTING, "--type", "0"], "cannot read '.*model.json'"),
        (["best", "{model}", "--type", "9"], "object type '9' is not a code"),
        (["train-fnn", "{missing}.csv", "--out", "{missing}"], "cannot read table"),
        (["train-fnn", "{bad}", "--out", "{missing}"],
         r"lacks column\(s\) angle; expected columns x, y, force, angle, object_type, success, "
         "found x, y, force, theta"),
    ],
)  # fmt: skip
def test_user_errors_are_one_line(capsys, model_dir, data_csv, tmp_path, argv, expected) -> None:
    bad = tmp_path / "bad.csv"
    pd.read_csv(data_csv).rename(columns={"angle": "theta"}).to_csv(bad, index=False)
    names = {"model": model_dir, "data": data_csv, "missing": tmp_path / "nothing", "bad": bad}
    line = run_error(capsys, [a.format(**names) for a in argv])
    assert re.search(expected, line), line


def test_sim_failures_are_dropped_with_a_warning(capsys, data_csv, tmp_path) -> None:
    table = pd.read_csv(data_csv)
    table["outcome"] = np.where(np.arange(len(table)) < 3, "sim_failure", "success")
    path = tmp_path / "with_failures.csv"
    table.to_csv(path, index=False)
    with pytest.warns(GraspLensWarning, match="dropped 3 of 400 rows whose outcome is sim_failure"):
        code, _, _ = run(capsys, ["train-fnn", str(path), "--out", str(tmp_path / "m"),
                                  "--epochs", "1", "--no-progress"])  # fmt: skip
    assert code == 0


def test_the_cli_and_its_help_do_not_import_torch() -> None:
    code = ("import sys; from grasplens.cli import main; main(['train-fnn', '--help']); "
            "sys.exit(3 if 'torch' in sys.modules else 0)")  # fmt: skip
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr


def test_best_takes_its_old_spelling_n_with_a_note(capsys, model_dir) -> None:
    code, old, err = run(capsys, ["best", str(model_dir), "--n", "2", "--no-progress"])
    assert code == 0 and err == "note: --n is now --n-settings\n"
    assert old == run(capsys, ["best", str(model_dir), "--n-settings", "2"])[1]
    line = run_error(capsys, ["best", str(model_dir), "--n", "2", "--n-settings", "3"])
    assert "--n and --n-settings are one option" in line


@pytest.mark.parametrize(
    ("value", "expected"),
    [
        ("nan", "Invalid value for '--x': 'nan' is not a finite number"),
        ("-inf", "Invalid value for '--x': '-inf' is not a finite number"),
        ("1e400", "Invalid value for '--x': '1e400' is not a finite number"),
        ("one", "Invalid value for '--x': 'one' is not a number"),
        ("1e308", "the setting: x = 1e+308 is too large for the network"),
    ],
)
def test_predict_refuses_a_value_the_network_cannot_take(capsys, model_dir, value, expected):
    argv = ["predict", str(model_dir), "--x", value, "--y", "-0.9", "--force", "8", "--angle",
            "0.5", "--type", "0"]  # fmt: skip
    line = run_error(capsys, argv)
    assert expected in line, line


def test_predict_a_csv_row_too_large_for_the_network_names_the_row(capsys, model_dir, tmp_path):
    table = synthetic_fnn_table(4, seed=1).drop(columns=["success", "truth"])
    table["force"] = table["force"].astype(float)
    table.loc[2, "force"] = 1e300
    table.to_csv(tmp_path / "s.csv", index=False)
    line = run_error(capsys, ["predict", str(model_dir), "--csv", str(tmp_path / "s.csv")])
    assert "'" + str(tmp_path / "s.csv") + "': row 2: force = 1e+300 is too large" in line


def test_both_predict_forms_warn_in_the_same_words(capsys, model_dir, tmp_path) -> None:
    model = load_fnn(model_dir)
    low, high = model.feature_low_[0], model.feature_high_[0]
    argv = ["predict", str(model_dir), "--x", "0.3", "--y", "-0.9", "--force", "8", "--angle",
            "0.5", "--type", "0"]  # fmt: skip
    code, _, single = run(capsys, argv)
    assert code == 0
    table = pd.DataFrame({"x": [-1.0, 0.3, 0.4], "y": -0.9, "force": 8, "angle": 0.5,
                          "object_type": 0})  # fmt: skip
    table.to_csv(tmp_path / "s.csv", index=False)
    code, _, batch = run(capsys, ["predict", str(model_dir), "--csv", str(tmp_path / "s.csv")])
    assert code == 0
    for err, where in ((single, ""), (batch, " in row 1 and 1 more")):
        lines = err.splitlines()
        assert lines == [
            "warning: outside the training data, the prediction extrapolates: "
            f"x = 0.3{where} (trained on {low:g} .. {high:g})",
            f"warning: outside the paper's ranges: x = 0.3{where} (the paper: -1.5 .. -0.8); "
            "fine for a model trained in your own units, else check the units (an angle in "
            "degrees, say)",
        ]


def test_predict_json_gives_the_probability_setting_and_warnings(capsys, model_dir, tmp_path):
    code, out, _ = run(capsys, ["predict", str(model_dir), *SETTING, "--type", "1", "--json"])
    assert code == 0
    document = json.loads(out)
    _, plain, _ = run(capsys, ["predict", str(model_dir), *SETTING, "--type", "1"])
    assert f"{document['probability']:.4f}" == plain.strip()
    assert document["setting"]["type_name"] == "handle_rough" and document["warnings"] == []
    table = synthetic_fnn_table(3, seed=2).drop(columns=["success", "truth"])
    table.to_csv(tmp_path / "s.csv", index=False)
    code, out, err = run(capsys, ["predict", str(model_dir), "--csv", str(tmp_path / "s.csv"),
                                  "--out", str(tmp_path / "o"), "--json"])  # fmt: skip
    rows = json.loads(out)
    assert code == 0 and len(rows) == 3 and all(0 <= r["probability"] <= 1 for r in rows)
    written = pd.read_csv(tmp_path / "o" / "predictions.csv")
    np.testing.assert_allclose(written["probability"], [r["probability"] for r in rows])
    assert "3 predictions -> " in err


def test_train_fnn_shows_its_progress_by_epoch(capsys, data_csv, tmp_path, monkeypatch) -> None:
    import grasplens.cli.fnn as fnn_cli

    seen = []

    class Recorder(fnn_cli.Progress):
        def __call__(self, done, total):
            seen.append((done, total, self._progress is not None))

    monkeypatch.setattr(fnn_cli, "Progress", Recorder)
    argv = ["train-fnn", str(data_csv), "--out", str(tmp_path / "m"), "--epochs", "3"]
    assert run(capsys, argv)[0] == 0
    assert seen == [(1, 3, True), (2, 3, True), (3, 3, True)]
    seen.clear()
    assert run(capsys, [*argv, "--no-progress"])[0] == 0
    assert [s[2] for s in seen] == [False] * 3

"""The ``grasplens`` command: help with examples, one-line errors, simulate/resume/summary, demo."""

from __future__ import annotations

import importlib.util
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose

from grasplens import database
from grasplens.cli import main
from grasplens.demo import DEMO_OBJECTS
from grasplens.objects import load_object
from grasplens.sim.sampler import SurfaceSampler
from tests.cli_run import run

N_HYP = 20
SIMULATE = ["simulate", "box", "--context", "free_float", "--hypotheses", str(N_HYP), "--seed",
            "0", "--workers", "1", "--no-progress"]  # fmt: skip


def run_error(capsys, argv: list[str]) -> str:
    """Run a command that must fail as a user error; return its single stderr line."""
    code, _, err = run(capsys, argv)
    assert code != 0
    assert "Traceback" not in err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("error: ")
    return lines[0]


@pytest.fixture(scope="module")
def simulated(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("cli") / "box-db"
    assert main([*SIMULATE, "--out", str(out)]) == 0
    return out


# ------------------------------------------------------------------------------------------ help
@pytest.mark.parametrize(
    "argv",
    [
        [],
        ["objects"],
        ["objects", "list"],
        ["objects", "show"],
        ["simulate"],
        ["db"],
        ["db", "summary"],
        ["transfer"],
        ["robustness"],
        ["metrics"],
        ["train"],
        ["explain"],
        ["report"],
        ["demo"],
    ],
    ids=lambda argv: " ".join(argv) or "grasplens",
)
def test_every_command_has_help_with_an_example(capsys, argv):
    code, out, err = run(capsys, [*argv, "--help"])
    assert code == 0, err
    assert "Example" in out
    assert "Usage: grasplens" in out


def test_console_script_entry_point_works():
    script = Path(sys.executable).with_name("grasplens")
    assert script.is_file(), f"console script {script} is not installed (pip install -e .)"
    result = subprocess.run(
        [str(script), "--help"], capture_output=True, text=True, timeout=60, check=False
    )
    assert result.returncode == 0, result.stderr
    for command in ("objects", "simulate", "db", "demo"):
        assert command in result.stdout


# --------------------------------------------------------------------------------------- objects
def test_objects_list_names_every_builtin(capsys):
    code, out, _ = run(capsys, ["objects", "list"])
    assert code == 0
    listed = {line.split()[0] for line in out.splitlines() if line.startswith("  ")}
    assert {"box", "cylinder", "sphere", "mug"} <= listed


def test_objects_list_json(capsys):
    code, out, _ = run(capsys, ["objects", "list", "--json"])
    assert code == 0
    assert set(json.loads(out)["builtin"]) == {
        "box",
        "cylinder",
        "sphere",
        "mug",
        "triangle",
        "star",
        "blob",
        "zigzag",
    }


def test_objects_show_mug_json(capsys):
    code, out, _ = run(capsys, ["objects", "show", "mug", "--json"])
    assert code == 0
    info = json.loads(out)
    assert info["name"] == "mug"
    assert info["mass_kg"] > 0
    probabilities = [pose["probability"] for pose in info["stable_poses"]]
    assert len(probabilities) >= 2
    assert probabilities == sorted(probabilities, reverse=True)
    # At most 8 poses are shown, so the probabilities are a share of all orientations.
    assert all(0 < p <= 1 for p in probabilities)
    assert sum(probabilities) <= 1 + 1e-9
    assert [pose["index"] for pose in info["stable_poses"]] == list(range(len(probabilities)))


def test_objects_show_table(capsys):
    code, out, _ = run(capsys, ["objects", "show", "box"])
    assert code == 0
    assert "0.0500 x 0.1500 x 0.2000 m" in out
    assert "table:0" in out


# ---------------------------------------------------------------------------------- user errors
def test_unknown_object_name(capsys):
    line = run_error(capsys, ["objects", "show", "teapot"])
    assert "'teapot'" in line


def test_missing_mesh_path(capsys, tmp_path):
    missing = tmp_path / "nowhere" / "part.obj"
    line = run_error(capsys, ["objects", "show", str(missing)])
    assert str(missing) in line
    assert "does not exist" in line


def test_context_with_bad_index(capsys, tmp_path):
    line = run_error(capsys, [*SIMULATE, "--context", "table:x", "--out", str(tmp_path / "o")])
    assert "'table:x'" in line


def test_unknown_context(capsys, tmp_path):
    argv = ["simulate", "box", "--context", "nowhere", "--hypotheses", "2", "--no-progress"]
    line = run_error(capsys, [*argv, "--out", str(tmp_path / "o")])
    assert "'nowhere'" in line


def test_zero_hypotheses(capsys, tmp_path):
    argv = ["simulate", "box", "--hypotheses", "0", "--no-progress", "--out", str(tmp_path / "o")]
    line = run_error(capsys, argv)
    assert "--hypotheses" in line
    assert "0" in line
    assert not (tmp_path / "o").exists()


def test_db_summary_of_a_missing_folder(capsys, tmp_path):
    missing = tmp_path / "no-db"
    line = run_error(capsys, ["db", "summary", str(missing)])
    assert str(missing) in line


def test_simulate_into_an_existing_run_with_another_seed_is_refused(capsys, simulated):
    argv = [*SIMULATE, "--out", str(simulated)]
    argv[argv.index("--seed") + 1] = "1"
    line = run_error(capsys, argv)
    assert "seed" in line
    assert "different configuration" in line
    assert len(database.read(simulated)) == N_HYP  # nothing was added


# ------------------------------------------------------------------------------ simulate and db
def test_ctrl_c_says_how_to_resume(capsys, tmp_path, monkeypatch):
    import grasplens.runner

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(grasplens.runner, "simulate", interrupted)
    code, _, err = run(capsys, [*SIMULATE, "--out", str(tmp_path / "db")])
    assert code == 130
    assert err.strip() == "interrupted; rerun the same command to resume"


def test_summary_counts_agree_with_the_database(capsys, simulated):
    code, out, _ = run(capsys, ["db", "summary", str(simulated), "--json"])
    assert code == 0
    records = json.loads(out)
    trials = database.read(simulated)
    assert [r["context"] for r in records] == ["free_float"]
    (record,) = records
    assert record["object"] == "box"
    assert record["n"] == N_HYP == len(trials)
    assert record["n_collision"] + record["n_simulated"] == record["n"]
    outcome_counts = trials["outcome"].value_counts()
    outcome_total = 0
    for key, value in record.items():
        if key.startswith("n_outcome_"):
            assert value == outcome_counts.get(key.removeprefix("n_outcome_"), 0), key
            outcome_total += value
    assert outcome_total == N_HYP
    assert record["n_success"] == outcome_counts.get("success", 0)


def test_summary_table_names_the_context(capsys, simulated):
    code, out, _ = run(capsys, ["db", "summary", str(simulated)])
    assert code == 0
    assert "free_float" in out
    assert "box" in out


def test_stored_poses_are_reproducible_from_seed_and_id(simulated):
    trials = database.read(simulated).sort_values("hypothesis_id")
    ids = trials["hypothesis_id"].to_numpy()
    assert_allclose(ids, np.arange(N_HYP), atol=0)
    expected = SurfaceSampler().sample(load_object("box").mesh, 0, ids)
    assert_allclose(trials[["pos_x", "pos_y", "pos_z"]].to_numpy(), expected.pos, atol=1e-12)
    stored_quat = trials[["quat_w", "quat_x", "quat_y", "quat_z"]].to_numpy()
    assert_allclose(stored_quat, expected.quat, atol=1e-12)


def test_rerunning_the_same_command_resumes(capsys, simulated):
    code, _, err = run(capsys, [*SIMULATE, "--out", str(simulated)])
    assert code == 0, err
    assert f"0 trials simulated, {N_HYP} already stored" in err
    trials = database.read(simulated)
    assert len(trials) == N_HYP
    assert not trials.duplicated(["context", "hypothesis_id"]).any()


# ------------------------------------------------------------------------------------------ demo
def test_demo_writes_a_report_of_both_objects_and_three_contexts(capsys, tmp_path):
    argv = ["demo", "--out", str(tmp_path), "--hypotheses", str(N_HYP), "--workers", "1",
            "--soft-hypotheses", "40", "--sweep-samples", "240", "--epochs", "30",
            "--session-trials", "1"]  # fmt: skip
    code, out, err = run(capsys, [*argv, "--no-progress"])
    assert code == 0, err
    report = tmp_path / "report.html"
    assert str(report) in out
    html = report.read_text(encoding="utf-8")
    for text in ("free_float", "table:0", "table:1", *DEMO_OBJECTS.values()):
        assert text in html, text
    for name in DEMO_OBJECTS:  # one folder a name, no ':' in it
        trials = database.read(tmp_path / name)
        assert len(trials) == 3 * N_HYP
        assert set(trials["context"]) == {"free_float", "table:0", "table:1"}
    # Seed 000's experiment: ROC curves, the confusion matrix, two explanations with pictures.
    soft = database.read(tmp_path / "soft")
    assert set(soft["object"]) == {"triangle", "star", "blob", "zigzag"}
    assert "ROC curves" in html and "Confusion matrix" in html
    assert html.count("this implies the query grasp") >= 2
    # The success predictor's experiment: the sweep, the three models' table and the paper's
    # figures; without torch (make setup), a section that says how to install it.
    from grasplens.database.sweep import read_sweep

    assert "Success from operating parameters: Neural-network success prediction" in html
    if importlib.util.find_spec("torch") is None:
        assert "Not run: " in html and "grasplens[nn]" in html
    else:
        sweep = read_sweep(tmp_path / "sweep")
        assert len(sweep) == 240 and set(sweep["object_type"]) == {0, 1, 2, 3}
        assert "Gradient boosting" in html and "89.2" in html
    # Seed 002's experiment: a plan on a rendered partial cloud, executed, and a short session.
    assert "Power grasp plan (explore)" in html and "The planned grasp, executed" in html
    assert "Learning session: Power grasp on incomplete point clouds" in html
    assert "5 exploratory grasps, 1 per test session" in html
    network_figures = 6 if importlib.util.find_spec("torch") else 0
    assert html.count("data:image/png;base64,") >= 4 + 2 + 2 + network_figures + 2


# -------------------------------------------------------------------------------------- transfer
@pytest.fixture(scope="module")
def two_contexts(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("cli") / "mug-db"
    argv = ["simulate", "mug", "--context", "free_float", "--context", "table:0",
            "--hypotheses", "400", "--workers", "1", "--no-progress",
            "--out", str(out)]  # fmt: skip
    assert main(argv) == 0
    return out


def test_transfer_prints_tables_2_3_4_and_json_holds_the_same_mcc(capsys, two_contexts):
    from grasplens.analysis import confusion
    from grasplens.database import read

    code, out, err = run(capsys, ["transfer", str(two_contexts), "--source", "free_float"])
    assert code == 0, err
    for title in ("Table 2", "Table 3", "Table 4", "TP/(TP+FP)"):
        assert title in out
    expected = confusion(read(two_contexts), "free_float", "table:0").iloc[0]
    code, js, err = run(capsys, ["transfer", str(two_contexts), "--json"])
    data = json.loads(js)
    (cell,) = data["mcc"]["cells"]
    if expected.mcc != expected.mcc:  # undefined
        assert cell["value"] is None and " n/a" in out
    else:
        assert cell["value"] == pytest.approx(expected.mcc)
        assert f"{expected.mcc:.2f}" in out
    counts = {c["outcome in target"] + "/" + c["outcome in source"]: c["value"]
              for c in data["confusion"]["cells"]}  # fmt: skip
    assert counts["target success/source success"] == expected.tp
    assert counts["target failure/source success"] == expected.fp


def test_transfer_markdown_and_csv(capsys, two_contexts):
    code, md, _ = run(capsys, ["transfer", str(two_contexts), "--markdown"])
    assert code == 0 and md.count("| --- |") >= 4
    code, csv, _ = run(capsys, ["transfer", str(two_contexts), "--csv"])
    assert code == 0 and csv.startswith("source,target,gripper,preshape,object,tp,fn,fp,tn,")


def test_transfer_metrics_gives_an_auc_per_metric_and_context(capsys, two_contexts):
    code, out, err = run(capsys, ["transfer", str(two_contexts), "--metrics", "--json"])
    assert code == 0, err
    rows = json.loads(out)
    assert {r["context"] for r in rows} == {"free_float", "table:0"}
    assert {r["metric"] for r in rows} >= {"epsilon", "gws_volume"}


def test_transfer_with_an_unknown_source_context(capsys, two_contexts):
    line = run_error(capsys, ["transfer", str(two_contexts), "--source", "table:7"])
    assert "table:7" in line


def test_report_writes_a_self_contained_html(capsys, two_contexts, tmp_path):
    path = tmp_path / "r.html"
    code, out, err = run(capsys, ["report", str(two_contexts), "--html", str(path)])
    assert code == 0, err
    text = path.read_text()
    assert "Transfer between contexts" in text and "MCC" in text


def test_robustness_simulates_neighbours_of_successes(capsys, two_contexts, tmp_path):
    nb = tmp_path / "nb"
    argv = ["robustness", str(two_contexts), "--successes", "3", "--in", "free_float",
            "--k", "4", "--out", str(nb), "--workers", "1", "--no-progress", "--json"]  # fmt: skip
    code, out, err = run(capsys, argv)
    assert code == 0, err
    data = json.loads(out)
    assert len(data["parents"]) == 3
    assert {r["context"] for r in data["per_context"]} == {"free_float", "table:0"}
    for row in data["per_parent"]:
        assert row["n"] == 4
        assert row["robustness"] is None or 0.0 <= row["robustness"] <= 1.0


def test_robustness_needs_ids_or_successes(capsys, two_contexts, tmp_path):
    line = run_error(capsys, ["robustness", str(two_contexts), "--out", str(tmp_path / "nb")])
    assert "--ids" in line and "--successes" in line
    line = run_error(
        capsys, ["robustness", str(two_contexts), "--ids", "1,x", "--out", str(tmp_path / "nb")]
    )
    assert "'1,x'" in line


def test_robustness_in_a_context_without_successes_names_the_run_contexts(
    capsys, simulated, tmp_path
):
    argv = ["robustness", str(simulated), "--successes", "2", "--context", "table:0",
            "--out", str(tmp_path / "nb")]  # fmt: skip
    line = run_error(capsys, argv)
    assert f"'table:0' is not a context of '{simulated}'; expected one of free_float" in line
    assert not (tmp_path / "nb").exists()


def test_robustness_of_a_run_with_no_trials_yet_is_a_clear_error(capsys, tmp_path):
    from grasplens.runner import RunConfig

    # A run interrupted before its first batch was written: run.json, no trials.
    out = tmp_path / "db"
    database.open_run(out, RunConfig(objects=("box",), contexts=("table:0",)).to_dict())
    line = run_error(capsys, ["robustness", str(out), "--successes", "2", "--out",
                              str(tmp_path / "nb")])  # fmt: skip
    # --in defaults to the run's first context.
    assert f"no successful hypothesis in context 'table:0' of {out}" in line


# ------------------------------------------------------------------- metrics, train and explain
def test_metrics_of_an_annotation_file_with_a_bad_entry(capsys, tmp_path):
    entries = [
        {"id": "a", "image": "a.png", "contacts": [[0, 0], [10, 0], [5, 8.66]],
         "contour": [[-5, -5], [15, -5], [5, 15]], "label": "success"},
        {"id": "b", "image": "b.png", "contacts": [], "contour": [[0, 0], [1, 0], [0, 1]]},
        {"id": "c", "image": "c.png", "contacts": [[0, 0], [4, 0], [0, 4]],
         "contour": [[-1, -1], [6, -1], [-1, 6]], "com": [1, 1], "label": False},
    ]  # fmt: skip
    path = tmp_path / "ann.json"
    path.write_text(json.dumps({"entries": entries}))
    table = tmp_path / "m.csv"
    code, out, err = run(capsys, ["metrics", str(path), "--out", str(table)])
    assert code == 0, err
    assert "entry 1 ('b')" in err and "contacts" in err
    assert "2 of 3 entries measured" in err
    import pandas as pd

    rows = pd.read_csv(table)
    assert len(rows) == 3
    assert rows.loc[0, "q1"] == pytest.approx(1.0, abs=1e-3)  # equilateral
    assert rows["q1"].isna().tolist() == [False, True, False]


@pytest.fixture(scope="module")
def soft_db(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("cli") / "soft"
    argv = ["simulate", "triangle", "star", "blob", "zigzag", "--gripper", "soft_hand",
            "--sampler", "top_down", "--context", "table:0", "--hypotheses", "40",
            "--workers", "1", "--no-progress", "--out", str(out)]  # fmt: skip
    assert main(argv) == 0
    return out


def test_train_writes_models_plots_and_evaluation(capsys, soft_db, tmp_path):
    models = tmp_path / "models"
    code, out, err = run(capsys, ["train", str(soft_db), "--features", "q1,q2", "--out",
                                  str(models), "--json"])  # fmt: skip
    assert code == 0, err
    evaluation = json.loads(out)
    assert set(evaluation["models"]) == {"threshold", "svc", "rf", "dt"}
    for name in ("threshold.json", "threshold.skops", "svc.skops", "rf.skops", "dt.skops",
                 "roc.png", "confusion.png", "evaluation.json"):  # fmt: skip
        assert (models / name).is_file(), name
    assert (models / "roc.png").read_bytes().startswith(b"\x89PNG")


def test_explain_writes_pictures_and_sentences(capsys, soft_db, tmp_path):
    models = tmp_path / "models"
    assert main(["train", str(soft_db), "--model", "threshold", "--out", str(models)]) == 0
    why = tmp_path / "why"
    argv = ["explain", str(soft_db), "--model", str(models / "threshold.json"),
            "--all-failures", "--limit", "2", "--out", str(why), "--json"]  # fmt: skip
    code, out, err = run(capsys, argv)
    assert code == 0, err
    explanations = json.loads(out)
    assert len(explanations) == 2
    assert all("this implies the query grasp" in e["sentence"] for e in explanations)
    assert (why / "000.png").is_file() and (why / "001.json").is_file()
    line = run_error(capsys, ["explain", str(soft_db), "--model", str(models / "threshold.json"),
                              "--grasp", "nope/1", "--out", str(why)])  # fmt: skip
    assert "nope/1" in line
    line = run_error(capsys, ["explain", str(soft_db), "--model", str(models / "threshold.json"),
                              "--out", str(why)])  # fmt: skip
    assert "--all-failures" in line


def test_json_output_writes_numpy_values_as_numbers_and_names_a_type_it_cannot_write(capsys):
    from grasplens.cli.common import echo_json

    echo_json({"n": np.int64(3), "q": np.float32(0.5), "xyz": np.array([1.0, 2.0])})
    assert json.loads(capsys.readouterr().out) == {"n": 3, "q": 0.5, "xyz": [1.0, 2.0]}
    with pytest.raises(TypeError, match="not JSON serialisable: set"):
        echo_json({"ids": {1, 2}})


def test_simulate_json_says_what_the_run_did_and_a_resume_that_nothing_was_left(capsys, tmp_path):
    from grasplens.database import read

    argv = ["simulate", "box", "--context", "table:0", "--hypotheses", "12", "--workers", "1",
            "--no-progress", "--json", "--out", str(tmp_path / "db")]  # fmt: skip
    code, out, err = run(capsys, argv)
    assert code == 0, err
    first = json.loads(out)
    trials = read(tmp_path / "db")
    assert first["planned"] == first["simulated"] == len(trials) == 12
    assert first["already_stored"] == 0
    assert first["outcomes"] == trials["outcome"].value_counts().to_dict()
    code, out, err = run(capsys, argv)
    assert code == 0, err
    again = json.loads(out)
    assert (again["planned"], again["simulated"], again["already_stored"]) == (0, 0, 12)

"""``grasplens plan-session``: a tiny session round trip (JSON, files), help, one-line errors."""

from __future__ import annotations

import json
import os

os.environ.setdefault("MUJOCO_GL", "egl")

from grasplens.cli import main  # noqa: E402


def test_a_tiny_session_writes_its_files_and_prints_json(tmp_path, capsys):
    out = tmp_path / "s"
    args = ["plan-session", "--object", "mug", "--trials", "1", "--seed", "2",
            "--out", str(out), "--json"]  # fmt: skip
    assert main(args) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["paper"]["peak_success"] == 0.85
    assert set(summary["overall_per_object"]) == {"mug"}
    for name in ("session.json", "lssvm.json", "report.html", "curve.png", "grasp.png"):
        assert (out / name).is_file(), name
    stored = json.loads((out / "session.json").read_text())
    assert json.loads((out / "lssvm.json").read_text()) == stored["model"]  # for plan --lssvm
    assert stored["summary"] == {k: summary[k] for k in stored["summary"]}
    assert len(stored["grasps"]) == 5 + 1 + 1 + 1
    assert stored["config"]["seed"] == 2
    assert (
        "Learning session: Power grasp on incomplete point clouds"
        in (out / "report.html").read_text()
    )


def test_the_text_output_puts_rates_beside_the_papers(capsys):
    assert main(["plan-session", "--object", "mug", "--trials", "1"]) == 0
    out = capsys.readouterr().out
    assert "peak-v session" in out and "paper  85 %" in out and "paper  84 %" in out


def test_help_has_examples(capsys):
    assert main(["plan-session", "--help"]) == 0
    assert "grasplens plan-session --trials 2 --json" in capsys.readouterr().out


def test_an_unknown_object_is_one_line(capsys):
    assert main(["plan-session", "--object", "teapot", "--trials", "1"]) == 1
    err = capsys.readouterr().err
    assert err.startswith("error: session object 'teapot' is not a built-in")
    assert err.count("\n") == 1


def test_out_must_be_a_folder(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    assert main(["plan-session", "--trials", "1", "--out", str(blocker)]) == 2
    err = capsys.readouterr().err
    assert "'--out'" in err and "is a file" in err and err.count("\n") == 1


def test_zero_trials_is_a_usage_error(capsys):
    assert main(["plan-session", "--trials", "0"]) == 2
    assert "--trials" in capsys.readouterr().err


def test_a_bad_object_size_is_one_line_before_the_session_starts(capsys):
    import time

    start = time.perf_counter()
    assert main(["plan-session", "--object", "box:abc", "--trials", "1"]) == 1
    err = capsys.readouterr().err
    assert err == (
        "error: session object: object spec 'box:abc' is not valid; expected "
        "'box:<x>x<y>x<z> (full extents, m)', e.g. 'box:0.05x0.15x0.2'\n"
    )
    assert time.perf_counter() - start < 2.0  # nothing rendered or simulated


def test_a_session_too_large_for_the_online_model_is_refused_at_once(capsys):
    assert main(["plan-session", "--trials", "2000", "--no-progress"]) == 1
    err = capsys.readouterr().err
    assert err.startswith("error: session of 24,000 grasps (10000 exploratory")
    assert "expected at most 20,000" in err and err.count("\n") == 1


def test_the_progress_bar_follows_every_grasp(capsys, monkeypatch):
    import grasplens.cli.plan_session as cli_session

    seen = []

    class Recorder(cli_session.Progress):
        def __call__(self, done, total):
            seen.append((done, total, self._progress is not None))

    monkeypatch.setattr(cli_session, "Progress", Recorder)
    assert main(["plan-session", "--object", "mug", "--trials", "1", "--json"]) == 0
    assert [s[:2] for s in seen] == [(k, 8) for k in range(1, 9)] and all(s[2] for s in seen)
    seen.clear()
    assert main(["plan-session", "--object", "mug", "--trials", "1", "--no-progress"]) == 0
    out = capsys.readouterr().out
    assert seen and not any(s[2] for s in seen) and "(random seed 0)" in out

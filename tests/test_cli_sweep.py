"""``grasplens sweep``: runs, resumes, prints the success rate per type; one-line errors."""

from __future__ import annotations

import json

import grasplens.cli.sweep  # noqa: F401  (registers the command until cli/__init__ imports it)
from grasplens.cli import main
from grasplens.database.sweep import read_sweep
from grasplens.sim.sweep import OBJECT_TYPES


def test_sweep_writes_a_folder_and_prints_rates_per_type(tmp_path, capsys):
    out = tmp_path / "sw"
    args = ["sweep", "--out", str(out), "--samples", "12", "--workers", "1", "--no-progress"]
    assert main(args) == 0
    captured = capsys.readouterr()
    for name in ("handle_smooth", "handle_rough", "no_handle_smooth", "no_handle_rough"):
        assert name in captured.out
    assert "12 samples simulated, 0 already stored" in captured.err
    assert len(read_sweep(out)) == 12
    assert main(args) == 0
    assert "0 samples simulated, 12 already stored" in capsys.readouterr().err
    assert main([*args, "--json"]) == 0  # the same table as JSON
    rates = json.loads(capsys.readouterr().out)
    table = read_sweep(out)
    assert [r["name"] for r in rates] == list(OBJECT_TYPES)
    for r in rates:
        rows = table[table["object_type"] == r["object_type"]]
        assert (r["samples"], r["successes"]) == (len(rows), int(rows["success"].sum()))
        assert r["success_rate"] == (rows["success"].mean() if len(rows) else None)
    assert sum(r["samples"] for r in rates) == 12


def test_sweep_help_has_examples(capsys):
    assert main(["sweep", "--help"]) == 0
    assert "grasplens sweep --out sweep-db --samples 10000" in capsys.readouterr().out


def test_another_gripper_needs_a_force_range(tmp_path, capsys):
    assert main(["sweep", "--out", str(tmp_path / "a"), "--gripper", "soft_hand"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: --force-range LO HI is needed") and err.count("\n") == 1


def test_an_unknown_force_parameter_is_one_line(tmp_path, capsys):
    args = ["sweep", "--out", str(tmp_path / "b"), "--gripper", "soft_hand",
            "--force-param", "squeeze", "--force-range", "0.1", "0.3"]  # fmt: skip
    assert main(args) == 1
    err = capsys.readouterr().err
    assert "no numeric parameter 'squeeze'" in err and "joint_torque" in err
    assert err.count("\n") == 1

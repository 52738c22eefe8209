"""Contexts end to end: bin:0, shelf:0 and a user TOML context (a box obstacle beside the
object) simulate into one database, transfer from free_float, appear in the HTML report, and a
resume after the TOML changed is refused naming the file."""

from __future__ import annotations

import hashlib
import json
import textwrap

import numpy as np
import pytest

from grasplens.analysis import transfer_tables
from grasplens.database import read
from grasplens.errors import ConfigError
from grasplens.report.simulation import write_simulation_report
from grasplens.runner import RunConfig, simulate

HYPOTHESES = 600  # enough that the hand holds the cylinder in every context (MCC defined)
USER = """
name = "beside_box"
placement = { stable_pose = 0 }

[[elements]]
type = "plane"
name = "table"

[[elements]]
type = "box"
name = "crate"
size = [0.03, 0.1, 0.06]
pose = { position = [0.1, 0.0, 0.06], rpy = [0, 0, 0.2] }
friction = 0.5
"""
CONTEXTS = ("free_float", "bin:0", "shelf:0", "beside_box")


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    """(config, out, context file): the cylinder held by the three-finger hand in four contexts
    (the hand holds it often enough in each for the transfer to be defined)."""
    root = tmp_path_factory.mktemp("contexts")
    path = root / "beside.toml"
    path.write_text(textwrap.dedent(USER))
    config = RunConfig(
        objects=("cylinder",),
        contexts=("free_float", "bin:00", "shelf:0", str(path)),
        hypotheses=HYPOTHESES,
        gripper="sdh",
    )
    out = root / "db"
    stats = simulate(config, out, workers=2)  # the plan, contexts included, goes to workers
    assert stats.done == len(CONTEXTS) * HYPOTHESES
    return config, out, path


def test_every_context_is_stored_under_its_name(run):
    config, out, path = run
    assert config.contexts == ("free_float", "bin:0", "shelf:0", str(path.resolve()))
    trials = read(out)
    counts = trials.groupby("context")["outcome"].value_counts().unstack(fill_value=0)
    assert sorted(counts.index) == sorted(CONTEXTS)
    assert (counts.sum(axis=1) == HYPOTHESES).all()
    # The elements get in the way: more environment collisions than free floating (none), and
    # in a bin or under a board more than on the open user table.
    assert counts.loc["free_float", "collision"] == 0
    for name in ("bin:0", "shelf:0", "beside_box"):
        assert counts.loc[name, "collision"] > 0
        assert counts.loc[name, "success"] > 0
    assert counts.loc["bin:0", "collision"] > counts.loc["beside_box", "collision"]


def test_run_json_records_the_context_file_and_its_hash(run):
    _, out, path = run
    stored = json.loads((out / "run.json").read_text())
    assert stored["plan"]["contexts"] == list(CONTEXTS)
    files = [i for i in stored["plan"]["inputs"] if i["role"] == "context file"]
    assert files == [
        {
            "role": "context file",
            "name": "beside_box",
            "path": str(path.resolve()),
            "sha256": hashlib.sha256(path.read_bytes()).hexdigest(),
        }
    ]


def test_free_float_transfers_to_the_bin_the_shelf_and_the_user_context(run):
    _, out, _ = run
    mcc = transfer_tables(read(out), "free_float")["mcc"]
    targets = [t for _, t in mcc.index]
    assert sorted(targets) == sorted(CONTEXTS[1:])
    values = mcc.to_numpy(dtype=float)
    assert np.isfinite(values).all() and (np.abs(values) <= 1).all()


def test_the_report_shows_every_context_its_elements_and_their_transfer(run, tmp_path):
    _, out, path = run
    html = write_simulation_report(out, tmp_path / "report.html").read_text()
    for name in CONTEXTS:
        assert html.count(name) >= 3  # contexts table, success table, transfer tables
    assert "box &#x27;crate&#x27; 0.06 × 0.2 × 0.12 m (friction 0.5)" in html
    assert "box &#x27;board&#x27; fitted around the object" in html
    assert str(path.resolve()) in html
    assert "No transfer analysis" not in html


def test_a_resume_is_refused_once_the_context_file_changed(run, tmp_path):
    config, out, path = run
    again = simulate(config, out, workers=1)
    assert again.done == 0  # the same file: nothing left to do
    original = path.read_text()
    try:
        path.write_text(original.replace("friction = 0.5", "friction = 0.9"))
        with pytest.raises(ConfigError) as info:
            simulate(config, out, workers=1)
    finally:
        path.write_text(original)
    message = str(info.value)
    assert f"context file {str(path.resolve())!r} changed since the run" in message
    assert "Restore the file, or choose a new --out folder" in message

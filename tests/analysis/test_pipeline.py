"""Analyses of whole database folders: the checks made before several databases are joined."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from grasplens import database
from grasplens.analysis import AnalysisError
from grasplens.analysis.pipeline import load_trials, source_metric_auc
from grasplens.runner import RunConfig


def _database(out: Path, obj: str, friction: float = 0.8) -> Path:
    """A database of two free_float trials of ``obj``, written as a run with ``friction``."""
    config = RunConfig(objects=(obj,), hypotheses=2, friction=friction)
    database.open_run(out, config.to_dict())
    rows = [
        {"hypothesis_id": i, "object": obj, "gripper": "parallel_jaw", "preshape": "c0",
         "context": "free_float", "outcome": outcome}
        for i, outcome in enumerate(["success", "failure_missed"])
    ]  # fmt: skip
    database.write_batch(out, rows)
    return out


def test_the_same_database_given_twice_is_refused_naming_a_repeated_trial(tmp_path):
    out = _database(tmp_path / "box-db", "box")
    expected = f"the databases {[str(out), str(out)]} overlap: 2 trials appear twice (first: "
    with pytest.raises(AnalysisError, match=re.escape(expected)) as info:
        load_trials([out, out])
    message = str(info.value)
    assert "'object': 'box'" in message and "'hypothesis_id': 0" in message
    assert message.endswith("give each object's database once")


def test_metric_auc_of_databases_with_different_friction_names_each_friction(tmp_path):
    box = _database(tmp_path / "box-db", "box", friction=0.5)
    sphere = _database(tmp_path / "sphere-db", "sphere", friction=0.8)
    expected = f"different object friction ({{{str(box)!r}: 0.5, {str(sphere)!r}: 0.8}}); expected"
    with pytest.raises(AnalysisError, match=re.escape(expected)) as info:
        source_metric_auc([box, sphere], "free_float")
    assert str(info.value).endswith("analyse them separately")

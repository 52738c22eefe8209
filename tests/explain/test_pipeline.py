"""Explanations written to a folder, and the database lookup behind their pictures."""

from __future__ import annotations

import json
import re

import numpy as np
import pandas as pd
import pytest

from grasplens.database import open_run
from grasplens.errors import ExplainError
from grasplens.explain.pipeline import explain_to_folder, grasp_picture


class SumAbove:
    """Success iff the metric sum is at least 0.85 (no predict_proba: no probabilities)."""

    def predict(self, X):
        return (np.asarray(X).sum(axis=1) >= 0.85).astype(int)


def metrics(ids):
    return pd.DataFrame({"q1": [0.2, 0.9], "q2": [0.5, 0.9]}, index=ids)


@pytest.fixture
def empty_database(tmp_path):
    out = tmp_path / "db"
    open_run(out, {"objects": ["box:0.1x0.08x0.06"], "hypotheses": 2})
    return out


def test_a_grasp_in_none_of_the_databases_names_the_grasp_and_the_databases(
    empty_database, tmp_path
):
    key = "box/parallel_jaw/default/free_float/0"
    table = metrics([key, "box/parallel_jaw/default/free_float/1"])
    message = f"grasp {key!r} is in none of the databases {[str(empty_database)]}"
    with pytest.raises(ExplainError, match=re.escape(message)):
        explain_to_folder(
            SumAbove(), table, ["q1", "q2"], tmp_path / "why", grasps=[key],
            databases=[empty_database],
        )  # fmt: skip


def test_a_picture_of_a_photo_id_says_what_a_simulated_grasp_id_looks_like(empty_database):
    with pytest.raises(
        ExplainError,
        match=re.escape(
            "grasp 'metrics.csv/3' is not a simulated grasp; expected "
            "object/gripper/preshape/context/id"
        ),
    ):
        grasp_picture([empty_database], "metrics.csv/3")


def test_photos_explained_beside_databases_get_no_picture_instead_of_a_crash(
    empty_database, tmp_path
):
    table = metrics(["metrics.csv/0", "metrics.csv/1"])
    (e,) = explain_to_folder(
        SumAbove(), table, ["q1", "q2"], tmp_path / "why", grasps=["metrics.csv/0"],
        databases=[empty_database],
    )  # fmt: skip
    assert (e.query_id, e.alternative_id) == ("metrics.csv/0", "metrics.csv/1")
    written = json.loads((tmp_path / "why" / "explanations.json").read_text())
    assert [r["png"] for r in written] == ["000.png"]
    assert (tmp_path / "why" / "000.png").stat().st_size > 0


@pytest.mark.parametrize("q1", [[0.2, 0.9], [np.nan, np.nan]], ids=["some finite", "none finite"])
def test_an_unknown_grasp_is_named_with_how_many_grasps_can_be_explained(tmp_path, q1):
    table = pd.DataFrame({"q1": q1, "q2": [0.5, 0.9]}, index=["a", "b"])
    usable = int(np.isfinite(q1).sum())
    with pytest.raises(
        ExplainError,
        match=re.escape(f"grasp(s) ['c'] not among the {usable} grasps with finite ['q1', 'q2']"),
    ):
        explain_to_folder(SumAbove(), table, ["q1", "q2"], tmp_path / "why", grasps=["c"])


def test_explanations_that_cannot_be_written_name_the_file(tmp_path):
    table = metrics(["metrics.csv/0", "metrics.csv/1"])
    folder = tmp_path / "why"
    (folder / "explanations.json" / "keep").mkdir(parents=True)  # a folder where the file goes
    target = folder / "explanations.json"
    with pytest.raises(ExplainError, match=re.escape(f"cannot write {str(target)!r}: ")):
        explain_to_folder(SumAbove(), table, ["q1", "q2"], folder, grasps=["metrics.csv/0"])
    assert (folder / "000.json").is_file()
    assert not [p for p in folder.iterdir() if p.name.startswith(".tmp-")]

"""Saving and loading models: skops with a type allow-list, JSON for the metric sum."""

from __future__ import annotations

import json
import re
import zipfile

import numpy as np
import pandas as pd
import pytest
import skops.io as sio

from grasplens.errors import LearnError
from grasplens.learn.models import MODELS, make_model
from grasplens.learn.persistence import load_model, save_model, save_threshold_json


@pytest.fixture(scope="module")
def data():
    rng = np.random.default_rng(1)
    X = pd.DataFrame(rng.random((50, 2)), columns=["q1", "q2"])
    y = ((X["q1"] + X["q2"] + 0.2 * rng.standard_normal(50)) > 1.0).astype(int).to_numpy()
    return X, y


@pytest.mark.parametrize("name", sorted(MODELS))
def test_skops_round_trip_predicts_the_same(name, data, tmp_path):
    X, y = data
    model = make_model(name).fit(X, y)
    loaded = load_model(save_model(model, tmp_path / f"{name}.skops"))
    np.testing.assert_array_equal(loaded.predict(X), model.predict(X))
    np.testing.assert_array_equal(loaded.predict_proba(X), model.predict_proba(X))


def test_json_round_trip_predicts_the_same(data, tmp_path):
    X, y = data
    model = make_model("threshold").fit(X, y)
    path = save_model(model, tmp_path / "threshold.json")
    doc = json.loads(path.read_text())
    assert doc["threshold"] == model.threshold_ and doc["features_added"] == ["q1", "q2"]
    loaded = load_model(path)
    np.testing.assert_array_equal(loaded.predict(X), model.predict(X))
    np.testing.assert_array_equal(loaded.predict_proba(X), model.predict_proba(X))


def test_json_of_another_model_raises(data, tmp_path):
    X, y = data
    with pytest.raises(LearnError, match="only a fitted MetricSumClassifier"):
        save_threshold_json(make_model("dt").fit(X, y), tmp_path / "dt.json")


def test_json_of_wrong_format_raises(tmp_path):
    path = tmp_path / "other.json"
    path.write_text(json.dumps({"format": "something/1"}))
    with pytest.raises(LearnError, match="format 'something/1'"):
        load_model(path)


class Foreign:
    """A type outside the allow-list (defined in a test module)."""


def test_untrusted_types_are_refused(tmp_path):
    path = tmp_path / "foreign.skops"
    sio.dump({"model": Foreign()}, path)
    with pytest.raises(LearnError, match="refusing to load"):
        load_model(path)


def test_unreadable_file_raises(tmp_path):
    path = tmp_path / "broken.skops"
    path.write_bytes(b"not a zip")
    with pytest.raises(LearnError, match="not a readable skops model file"):
        load_model(path)


@pytest.mark.parametrize(
    ("name", "message"),
    [
        ("dt.skops", "cannot save DecisionTreeClassifier to '{path}': "),
        ("threshold.json", "cannot write '{path}': "),
    ],
)
def test_saving_below_a_file_names_the_path(name, message, data, tmp_path):
    X, y = data
    (tmp_path / "taken").write_text("a file, not a folder")
    path = tmp_path / "taken" / name
    model = make_model(name.split(".")[0]).fit(X, y)
    with pytest.raises(
        LearnError, match=re.escape(message.format(path=path)) + ".*Not a directory"
    ):
        save_model(model, path)


def test_a_skops_file_with_a_truncated_array_cannot_be_loaded(data, tmp_path):
    X, y = data
    good = save_model(make_model("dt").fit(X, y), tmp_path / "dt.skops")
    bad = tmp_path / "truncated.skops"
    # The schema still reads (so the type check passes); the arrays it refers to do not.
    with zipfile.ZipFile(good) as src, zipfile.ZipFile(bad, "w") as dst:
        for member in src.namelist():
            content = src.read(member)
            dst.writestr(member, content[:20] if member.endswith(".npy") else content)
    with pytest.raises(LearnError, match=re.escape(f"cannot load model from '{bad}': ")):
        load_model(bad)


def test_json_without_the_fitted_fields_names_the_file_and_the_missing_field(tmp_path):
    path = tmp_path / "half.json"
    path.write_text(json.dumps({"format": "grasplens.metric_sum_classifier/1", "features": None}))
    with pytest.raises(
        LearnError,
        match=re.escape(f"'{path}': metric-sum classifier document is incomplete or malformed: ")
        + re.escape("KeyError('classes'); expected the fields threshold_to_dict writes"),
    ):
        load_model(path)


@pytest.mark.parametrize("broken", ["truncated", "folder"])
def test_unreadable_threshold_json_names_the_file(broken, tmp_path):
    path = tmp_path / "threshold.json"
    if broken == "folder":
        path.mkdir()
    else:
        path.write_text('{"format": ')
    with pytest.raises(
        LearnError, match=re.escape(f"cannot read metric-sum classifier JSON '{path}': ")
    ):
        load_model(path)

"""Seed 003's feed-forward network: the same seed gives the same weights, it learns a known truth,
and a saved model reloads to the same predictions while a model file that would run code is
refused unread."""

from __future__ import annotations

import json
import pickle
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from numpy.testing import assert_array_equal
from sklearn.base import clone
from sklearn.metrics import roc_auc_score

from grasplens.errors import LearnError
from grasplens.learn.fnn import FNNClassifier
from grasplens.learn.fnn_data import FNN_FEATURES, split_fnn_table, synthetic_fnn_table
from grasplens.learn.fnn_files import MODEL_JSON, MODEL_PT, load_fnn, save_fnn

torch = pytest.importorskip(
    "torch", reason="needs PyTorch (the nn extra): make setup-all, or pip install -e '.[nn]'"
)

EPOCHS = 25


@pytest.fixture(scope="module")
def parts() -> tuple[pd.DataFrame, pd.DataFrame]:
    return split_fnn_table(synthetic_fnn_table(1200, seed=5), seed=0)


@pytest.fixture(scope="module")
def fitted(parts) -> FNNClassifier:
    train, test = parts
    return FNNClassifier(epochs=EPOCHS, random_state=3).fit(
        train, train["success"], eval_set=(test, test["success"])
    )


@pytest.fixture()
def saved(fitted, tmp_path: Path) -> Path:
    return save_fnn(fitted, tmp_path / "model")


def _weights(model: FNNClassifier) -> dict[str, np.ndarray]:
    return {k: v.numpy().copy() for k, v in model.module_.state_dict().items()}


def test_the_same_seed_gives_the_same_weights_bit_for_bit(parts, fitted) -> None:
    train, _ = parts
    again = FNNClassifier(epochs=EPOCHS, random_state=3).fit(train, train["success"])
    first, second = _weights(fitted), _weights(again)
    assert first.keys() == second.keys()
    for name in first:
        assert_array_equal(first[name], second[name])
    other = FNNClassifier(epochs=EPOCHS, random_state=4).fit(train, train["success"])
    assert not np.array_equal(first["0.weight"], _weights(other)["0.weight"])


def test_fitting_leaves_the_global_torch_state_alone(parts) -> None:
    train, _ = parts
    threads = torch.get_num_threads()
    torch.manual_seed(123)
    expected = torch.rand(3)
    torch.manual_seed(123)
    FNNClassifier(epochs=2, random_state=0).fit(train, train["success"])
    assert torch.equal(torch.rand(3), expected)
    assert torch.get_num_threads() == threads


def test_it_learns_the_synthetic_truth(parts, fitted) -> None:
    _, test = parts
    p = fitted.predict_proba(test)[:, 1]
    assert roc_auc_score(test["success"], p) > 0.8
    assert roc_auc_score(test["success"], test["truth"]) - roc_auc_score(test["success"], p) < 0.05
    assert np.corrcoef(p, test["truth"])[0, 1] > 0.9


def test_probabilities_and_predictions_follow_the_classes(parts, fitted) -> None:
    _, test = parts
    proba = fitted.predict_proba(test)
    assert proba.shape == (len(test), 2) and proba.dtype == np.float64
    np.testing.assert_allclose(proba.sum(axis=1), 1.0, atol=1e-12)
    assert_array_equal(fitted.classes_, [False, True])
    assert_array_equal(fitted.predict(test), proba[:, 1] >= 0.5)
    array = test[list(FNN_FEATURES)].to_numpy(dtype=float)
    assert_array_equal(fitted.predict_proba(array), proba)


def test_history_has_one_loss_per_epoch_and_training_lowers_it(fitted) -> None:
    history = fitted.history_
    assert len(history["train_loss"]) == len(history["val_loss"]) == EPOCHS
    assert history["train_loss"][-1] < history["train_loss"][0] < 0.75
    assert history["val_loss"][-1] < history["val_loss"][0]


def test_scaling_is_fitted_on_the_training_rows_only(parts, fitted) -> None:
    train, _ = parts
    numbers = train[["x", "y", "force", "angle"]].to_numpy(dtype=float)
    np.testing.assert_allclose(fitted.scaler_mean_, numbers.mean(axis=0), rtol=1e-12)
    np.testing.assert_allclose(fitted.scaler_scale_, numbers.std(axis=0), rtol=1e-12)


def test_the_training_range_is_recorded_and_extrapolation_named(parts, fitted) -> None:
    train, test = parts
    numbers = train[["x", "y", "force", "angle"]].to_numpy(dtype=float)
    assert_array_equal(fitted.feature_low_, numbers.min(axis=0))
    assert_array_equal(fitted.feature_high_, numbers.max(axis=0))
    assert fitted.outside_training_range(train) == []
    far = test.head(3).assign(force=40.0, angle=-1.0)
    high_force, low_angle = fitted.feature_high_[2], fitted.feature_low_[3]
    assert fitted.outside_training_range(far) == [
        f"force = 40 (trained on {fitted.feature_low_[2]:g} .. {high_force:g})",
        f"angle = -1 (trained on {low_angle:g} .. {fitted.feature_high_[3]:g})",
    ]


def test_progress_is_called_once_per_epoch(parts) -> None:
    train, _ = parts
    calls: list[tuple[int, int]] = []
    FNNClassifier(epochs=3, random_state=0).fit(
        train, train["success"], progress=lambda d, t: calls.append((d, t))
    )
    assert calls == [(1, 3), (2, 3), (3, 3)]


def test_it_is_a_scikit_learn_estimator() -> None:
    model = FNNClassifier(epochs=7, batch_size=16, random_state=1)
    assert clone(model).get_params() == model.get_params()
    assert model.get_params()["epochs"] == 7


@pytest.mark.parametrize(
    "settings, match",
    [({"epochs": 0}, "epochs = 0; expected an integer >= 1"),
     ({"batch_size": 2.5}, "batch_size = 2.5"),
     ({"learning_rate": -1.0}, "learning_rate = -1.0; expected a number > 0")],
)  # fmt: skip
def test_bad_settings_are_named(parts, settings, match) -> None:
    train, _ = parts
    with pytest.raises(LearnError, match=match):
        FNNClassifier(**settings).fit(train, train["success"])


def test_bad_inputs_are_named(parts, fitted) -> None:
    train, test = parts
    with pytest.raises(LearnError, match=r"X has shape \(3, 4\); expected \(n, 5\)"):
        fitted.predict_proba(np.zeros((3, 4)))
    with pytest.raises(LearnError, match="expected both False/True"):
        FNNClassifier(epochs=1).fit(train, np.ones(len(train), dtype=bool))
    with pytest.raises(LearnError, match="X has 840 rows but y has 10"):
        FNNClassifier(epochs=1).fit(train, train["success"].to_numpy()[:10].tolist() * 1)
    with pytest.raises(LearnError, match="eval_set's labels"):
        FNNClassifier(epochs=1).fit(train, train["success"], eval_set=(test, np.full(len(test), 7)))
    with pytest.raises(LearnError, match="not fitted"):
        FNNClassifier().predict_proba(test)


def test_a_missing_torch_says_how_to_install_it(parts, monkeypatch) -> None:
    train, _ = parts
    monkeypatch.setitem(sys.modules, "torch", None)  # what `import torch` meets when it is absent
    with pytest.raises(
        LearnError, match=r"pip install 'grasplens\[nn\]'.*download.pytorch.org/whl/cpu"
    ):
        FNNClassifier(epochs=1).fit(train, train["success"])


# ------------------------------------------------------------------------------------ persistence
def test_a_reloaded_model_predicts_exactly_the_same(parts, fitted, saved) -> None:
    _, test = parts
    loaded = load_fnn(saved)
    assert_array_equal(loaded.predict_proba(test), fitted.predict_proba(test))
    assert loaded.history_ == fitted.history_
    assert_array_equal(loaded.feature_low_, fitted.feature_low_)
    assert_array_equal(loaded.feature_high_, fitted.feature_high_)
    assert loaded.get_params() == fitted.get_params()
    document = json.loads((saved / MODEL_JSON).read_text())
    assert document["features"] == list(FNN_FEATURES)
    assert document["settings"]["epochs"] == EPOCHS and document["versions"]["torch"]


def test_the_model_file_is_a_plain_state_dict(saved) -> None:
    state = torch.load(saved / MODEL_PT, weights_only=True)
    assert {k: tuple(v.shape) for k, v in state.items()} == {
        "0.weight": (64, 8), "0.bias": (64,), "2.weight": (64, 64), "2.bias": (64,),
        "4.weight": (1, 64), "4.bias": (1,),
    }  # fmt: skip


class _WritesMarker:
    """Unpickled, it runs ``exec`` with code that creates a file: what a hostile model would do."""

    def __init__(self, marker: Path) -> None:
        self.marker = marker

    def __reduce__(self):
        return (exec, (f"import pathlib; pathlib.Path({str(self.marker)!r}).write_text('ran')",))


def test_a_model_file_that_would_run_code_is_refused_unread(saved, tmp_path: Path) -> None:
    marker = tmp_path / "marker"
    state = torch.load(saved / MODEL_PT, weights_only=True)
    state["0.bias"] = _WritesMarker(marker)
    torch.save(state, saved / MODEL_PT)
    with pytest.raises(
        LearnError,
        match="not a state_dict of tensors and was refused unread "
        r"\(weights-only unpickler: Unsupported global: GLOBAL exec was not an allowed global",
    ):
        load_fnn(saved)
    assert not marker.exists()
    torch.load(saved / MODEL_PT, weights_only=False)  # the file really is hostile:
    assert marker.exists()  # an unsafe load runs its code


def _edit_json(saved: Path, edit) -> None:
    document = json.loads((saved / MODEL_JSON).read_text())
    edit(document)
    (saved / MODEL_JSON).write_text(json.dumps(document))


@pytest.mark.parametrize(
    "edit, match",
    [
        (lambda d: d.update(format="other/1"), "has format 'other/1'; expected 'grasplens.fnn/1'"),
        (lambda d: d.update(features=["x", "y"]), "'features' is \\['x', 'y'\\]; expected"),
        (lambda d: d["settings"].pop("epochs"), "lacks 'settings.epochs'"),
        (
            lambda d: d["settings"].update(hidden_units="64"),
            "'settings.hidden_units' is '64'; expected int",
        ),
        (lambda d: d["settings"].update(hidden_units=0), "expected an integer >= 1"),
        (lambda d: d["settings"].update(epochs=True), "'settings.epochs' is True; expected int"),
        (
            lambda d: d["scaling"].update(mean=[0, 1]),
            "'scaling.mean' is \\[0, 1\\]; expected 4 numbers",
        ),
        (lambda d: d["scaling"].update(scale=[1, 1, 0, 1]), "expected all > 0"),
        (lambda d: d["scaling"].pop("low"), "lacks 'scaling.low'"),
        (
            lambda d: d["scaling"].update(low=[0, 0, 11, 0]),
            r"'scaling.low' \[0.0, 0.0, 11.0, 0.0\] exceeds 'scaling.high' .*; expected low <=",
        ),
        (lambda d: d.update(classes=["a", "b"]), "'classes' is \\['a', 'b'\\]"),
    ],
)
def test_a_wrong_model_json_is_named(saved, edit, match) -> None:
    _edit_json(saved, edit)
    with pytest.raises(LearnError, match=match):
        load_fnn(saved)


def test_the_state_dict_must_fit_the_architecture(saved) -> None:
    _edit_json(saved, lambda d: d["settings"].update(hidden_units=32))
    with pytest.raises(
        LearnError, match=r"tensor '0.weight' has shape \(64, 8\); expected \(32, 8\)"
    ):
        load_fnn(saved)


def test_missing_or_foreign_tensors_are_named(saved) -> None:
    state = torch.load(saved / MODEL_PT, weights_only=True)
    state["extra"] = state.pop("4.bias")
    torch.save(state, saved / MODEL_PT)
    with pytest.raises(LearnError, match=r"holds the tensors .*'extra'.*; expected .*'4.bias'"):
        load_fnn(saved)


def test_a_non_finite_weight_is_refused(saved) -> None:
    state = torch.load(saved / MODEL_PT, weights_only=True)
    state["2.bias"][0] = float("nan")
    torch.save(state, saved / MODEL_PT)
    with pytest.raises(LearnError, match="tensor '2.bias' holds non-finite values"):
        load_fnn(saved)


@pytest.mark.parametrize(
    "damage, match",
    [
        (lambda d: (d / MODEL_JSON).unlink(), "cannot read .*model.json"),
        (lambda d: (d / MODEL_JSON).write_text("{"), "model.json' is not valid JSON"),
        (lambda d: (d / MODEL_PT).write_bytes(b"garbage"), "model.pt' is not a state_dict"),
        (lambda d: (d / MODEL_PT).write_bytes(b""), "cannot read .*model.pt.*EOFError"),
        (lambda d: (d / MODEL_PT).unlink(), "cannot read .*model.pt.*No such file"),
        (
            lambda d: (d / MODEL_PT).write_bytes(pickle.dumps([1, 2])),
            "model.pt' is not a state_dict",
        ),
        (lambda d: torch.save([1, 2], d / MODEL_PT), "model.pt' holds the tensors list"),
    ],
)
def test_damaged_files_are_named(saved, damage, match) -> None:
    damage(saved)
    with pytest.raises(LearnError, match=match):
        load_fnn(saved)


def test_save_refuses_an_unfitted_model(tmp_path: Path) -> None:
    with pytest.raises(LearnError, match="not fitted"):
        save_fnn(FNNClassifier(), tmp_path / "m")


def test_save_into_a_file_path_is_a_learn_error(fitted, tmp_path: Path) -> None:
    (tmp_path / "file").write_text("x")
    with pytest.raises(LearnError, match="cannot save the network to"):
        save_fnn(fitted, tmp_path / "file")


def test_a_model_json_beyond_its_limit_is_refused_unread(saved, monkeypatch) -> None:
    import grasplens.learn.fnn_files as fnn_files

    monkeypatch.setattr(fnn_files, "MAX_FNN_JSON_BYTES", 100)
    size = (saved / MODEL_JSON).stat().st_size
    with pytest.raises(LearnError, match=rf"model.json' is {size:,} bytes .*at most 100 bytes"):
        load_fnn(saved)


def test_weights_whose_archive_inflates_beyond_the_limit_are_refused_unread(
    saved, monkeypatch
) -> None:
    import grasplens.learn.limits as limits

    monkeypatch.setattr(limits, "MAX_MEMBER_BYTES", 100)
    with pytest.raises(LearnError, match=r"network weights '.*model.pt': member '.*' is [\d,]+ "
                       r"bytes uncompressed.*MAX_MEMBER_BYTES"):  # fmt: skip
        load_fnn(saved)

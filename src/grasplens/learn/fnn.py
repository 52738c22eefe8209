"""Seed 003's feed-forward network: success probability from how the gripper is used.

:class:`FNNClassifier` is a scikit-learn estimator around a small PyTorch network: inputs x, y,
force, angle (standardised with the training rows' mean and deviation) and the object type
one-hot (4), i.e. 8 inputs; two hidden layers of 64 ReLU units; one sigmoid output, the
probability of success. It is trained with binary cross-entropy and Adam (lr 0.001) for 1000
epochs of shuffled mini-batches. :func:`save_fnn` writes a model folder as a PyTorch
``state_dict`` (tensors only) plus a JSON document; :func:`load_fnn` reads it back with
``torch.load(weights_only=True)``, so a model file cannot run code (both in
:mod:`grasplens.learn.fnn_files`). Not for data loading (see
:mod:`grasplens.learn.fnn_data`) or the comparison with baselines (see
:mod:`grasplens.learn.fnn_study`).

torch is an optional extra, imported only when a network is built or loaded.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import pandas as pd
from sklearn.base import BaseEstimator, ClassifierMixin

from grasplens.errors import LearnError
from grasplens.learn.fnn_data import (
    FNN_FEATURES,
    FNN_RANGES,
    NUMERIC_FEATURES,
    OBJECT_TYPES,
    check_fnn_features,
)

__all__ = [
    "FNNClassifier",
    "N_INPUTS",
    "import_torch",
]

#: Inputs of the network: the 4 standardised numbers and the 4 one-hot object types.
N_INPUTS = len(NUMERIC_FEATURES) + len(OBJECT_TYPES)
_INSTALL = (
    "install the optional extra: pip install 'grasplens[nn]' (for the CPU-only build, first "
    "pip install torch --index-url https://download.pytorch.org/whl/cpu)"
)


def import_torch() -> Any:
    """The ``torch`` module, or a LearnError saying how to install it."""
    try:
        import torch
    except ImportError as exc:
        raise LearnError(
            f"the feed-forward network needs PyTorch, which is missing: {_INSTALL}"
        ) from exc
    return torch


def _network(torch: Any, hidden_units: int) -> Any:
    """The module: Linear(8, h) ReLU Linear(h, h) ReLU Linear(h, 1); its output is the logit."""
    nn = torch.nn
    # Linear's constructor draws its default weights from the global generator; fork it so that
    # building a network leaves the caller's random stream as it was (the weights are redrawn
    # from a local generator in fit, or loaded).
    with torch.random.fork_rng(devices=[]):
        return nn.Sequential(
            nn.Linear(N_INPUTS, hidden_units),
            nn.ReLU(),
            nn.Linear(hidden_units, hidden_units),
            nn.ReLU(),
            nn.Linear(hidden_units, 1),
        )


def _expected_shapes(hidden_units: int) -> dict[str, tuple[int, ...]]:
    h = hidden_units
    return {
        "0.weight": (h, N_INPUTS),
        "0.bias": (h,),
        "2.weight": (h, h),
        "2.bias": (h,),
        "4.weight": (1, h),
        "4.bias": (1,),
    }


def _features(X: Any) -> pd.DataFrame:
    """``X`` (DataFrame with the feature columns, or (n, 5) array in FNN_FEATURES order) checked."""
    if not isinstance(X, pd.DataFrame):
        array = np.asarray(X, dtype=float)
        if array.ndim != 2 or array.shape[1] != len(FNN_FEATURES):
            raise LearnError(
                f"X has shape {array.shape}; expected (n, {len(FNN_FEATURES)}) with columns "
                f"{', '.join(FNN_FEATURES)}, or a DataFrame with those columns"
            )
        X = pd.DataFrame(array, columns=list(FNN_FEATURES))
    return check_fnn_features(X, origin="X", ranges=False)


def _outside(
    frame: pd.DataFrame, low: np.ndarray, high: np.ndarray, label: str, *, rows: bool = True
) -> list[str]:
    """``"x = 0.3 (trained on -1.5 .. -0.8)"`` per input of ``frame`` with a value outside
    [low, high] (its first such value; with ``rows``, the row and the count when ``frame`` has
    several rows)."""
    numbers = frame[list(NUMERIC_FEATURES)].to_numpy(dtype=float)
    lines = []
    for j, name in enumerate(NUMERIC_FEATURES):
        outside = np.flatnonzero((numbers[:, j] < low[j]) | (numbers[:, j] > high[j]))
        if len(outside) == 0:
            continue
        where = ""
        if rows and len(frame) > 1:
            more = f" and {len(outside) - 1} more" if len(outside) > 1 else ""
            where = f" in row {frame.index[outside[0]]!r}{more}"
        lines.append(f"{name} = {numbers[outside[0], j]:g}{where} ({label} {low[j]:g} .. "
                     f"{high[j]:g})")  # fmt: skip
    return lines


def _binary_labels(y: Any) -> tuple[np.ndarray, np.ndarray]:
    """(classes_, (n,) float 0/1) of labels given as bools or 0/1."""
    values = np.asarray(y)
    classes = np.unique(values)
    if not set(classes.tolist()) <= {0, 1} or len(classes) != 2:
        raise LearnError(
            f"y holds the classes {classes.tolist()[:5]}; expected both False/True (or 0/1): "
            "the network predicts the probability of success"
        )
    return classes, (values == classes[1]).astype(np.float32)


class FNNClassifier(ClassifierMixin, BaseEstimator):
    """Seed 003's feed-forward success predictor, scikit-learn style.

    Parameters
    ----------
    epochs : passes over the training rows (the paper: 1000).
    batch_size : rows per Adam step; the rows are shuffled each epoch (the paper gives none;
        64 makes 110 steps an epoch on the paper's 7,000 rows).
    learning_rate : Adam's (the paper: 0.001).
    hidden_units : width of each of the two hidden layers (the paper: 64).
    random_state : seed of the initial weights and the shuffling (a local ``torch.Generator``,
        so the global torch seed is neither used nor changed); None draws one. On CPU, the same
        seed and data give the same weights bit for bit.

    Fitted attributes
    -----------------
    module_ : torch.nn.Sequential, float32; its output is the logit (the sigmoid is applied in
        :meth:`predict_proba`; training uses ``BCEWithLogitsLoss``, the same loss as sigmoid then
        BCE, computed stably).
    scaler_mean_, scaler_scale_ : (4,) float64, mean and deviation of x, y, force, angle over
        the training rows (a constant column gets scale 1).
    feature_low_, feature_high_ : (4,) float64, the training rows' range of x, y, force, angle:
        where the network has seen data (best settings are sought there; predictions outside
        extrapolate, see :meth:`outside_training_range`).
    history_ : {"train_loss": [epochs floats], "val_loss": [...]}: the mean BCE over each
        epoch's mini-batches, and over ``eval_set`` after the epoch (empty without one).
    classes_ : (2,) the label values; ``predict_proba``'s columns follow them.
    seed_ : int, the seed used.
    """

    def __init__(
        self,
        *,
        epochs: int = 1000,
        batch_size: int = 64,
        learning_rate: float = 1e-3,
        hidden_units: int = 64,
        random_state: int | None = None,
    ) -> None:
        self.epochs = epochs
        self.batch_size = batch_size
        self.learning_rate = learning_rate
        self.hidden_units = hidden_units
        self.random_state = random_state

    # ------------------------------------------------------------------------------- inputs
    def _inputs(self, X: Any, origin: str = "X") -> np.ndarray:
        """(n, 8) float32: standardised x, y, force, angle then the one-hot object type.

        Raises LearnError (naming ``origin``, the row, the input and its value) for a value so
        far from the training data that it does not fit the network's float32 once scaled
        (``x = 1e308`` would otherwise give a probability of NaN).
        """
        frame = _features(X)
        numbers = frame[list(NUMERIC_FEATURES)].to_numpy(dtype=float)
        with np.errstate(over="ignore", invalid="ignore"):
            scaled = ((numbers - self.scaler_mean_) / self.scaler_scale_).astype(np.float32)
        bad = np.argwhere(~np.isfinite(scaled))
        if len(bad):
            row, column = (int(v) for v in bad[0])
            name = NUMERIC_FEATURES[column]
            where = f"row {frame.index[row]!r}: " if len(frame) > 1 else ""
            more = f" (and {len(bad) - 1} more values)" if len(bad) > 1 else ""
            raise LearnError(
                f"{origin}: {where}{name} = {numbers[row, column]:g} is too large for the "
                f"network{more}: scaled by its training data it leaves float32's range (about "
                f"3.4e38); expected values near the training range "
                f"{self.feature_low_[column]:g} .. {self.feature_high_[column]:g}"
            )
        one_hot = np.eye(len(OBJECT_TYPES))[frame["object_type"].to_numpy(dtype=int)]
        return np.hstack([scaled, one_hot.astype(np.float32)])

    def _check_settings(self) -> None:
        for name in ("epochs", "batch_size", "hidden_units"):
            value = getattr(self, name)
            if not isinstance(value, (int, np.integer)) or value < 1:
                raise LearnError(f"FNNClassifier {name} = {value!r}; expected an integer >= 1")
        if not self.learning_rate > 0:
            raise LearnError(
                f"FNNClassifier learning_rate = {self.learning_rate!r}; expected a number > 0"
            )

    # ---------------------------------------------------------------------------------- fit
    def fit(
        self,
        X: Any,
        y: Any,
        *,
        eval_set: tuple[Any, Any] | None = None,
        progress: Callable[[int, int], None] | None = None,
    ) -> FNNClassifier:
        """Train on ``X`` ((n, 5) or a DataFrame with :data:`FNN_FEATURES`) and ``y`` ((n,) bool).

        ``eval_set = (X_val, y_val)`` adds its loss after every epoch to ``history_["val_loss"]``
        (it is not used for fitting). ``progress(done, total)`` is called after each epoch.
        """
        torch = import_torch()
        self._check_settings()
        threads = torch.get_num_threads()
        # A network this small trains about 3x faster on one thread than on two (the threads'
        # hand-offs cost more than the matrix products); the caller's setting is restored.
        torch.set_num_threads(1)
        try:
            return self._fit(torch, X, y, eval_set, progress)
        finally:
            torch.set_num_threads(threads)

    def _fit(
        self,
        torch: Any,
        X: Any,
        y: Any,
        eval_set: tuple[Any, Any] | None,
        progress: Callable[[int, int], None] | None,
    ) -> FNNClassifier:
        frame = _features(X)
        classes, target = _binary_labels(y)
        if len(target) != len(frame):
            raise LearnError(f"X has {len(frame)} rows but y has {len(target)}; expected equal")
        numbers = frame[list(NUMERIC_FEATURES)].to_numpy(dtype=float)
        self.classes_ = classes
        self.n_features_in_ = len(FNN_FEATURES)
        self.scaler_mean_ = numbers.mean(axis=0)
        scale = numbers.std(axis=0)
        self.scaler_scale_ = np.where(scale > 0, scale, 1.0)
        self.feature_low_, self.feature_high_ = numbers.min(axis=0), numbers.max(axis=0)
        seed = self.random_state
        self.seed_ = (
            int(np.random.SeedSequence(seed).generate_state(1)[0]) if seed is None else int(seed)
        )
        inputs = torch.from_numpy(self._inputs(frame))
        labels = torch.from_numpy(target).reshape(-1, 1)
        val = None
        if eval_set is not None:
            val_y = np.asarray(eval_set[1])
            if not np.isin(val_y, classes).all():
                found = np.unique(val_y).tolist()[:5]
                raise LearnError(f"eval_set's labels {found} are not the training classes "
                                 f"{classes.tolist()}; expected the same")  # fmt: skip
            val_target = (val_y == classes[1]).astype(np.float32).reshape(-1, 1)
            val = (torch.from_numpy(self._inputs(eval_set[0])), torch.from_numpy(val_target))
        generator = torch.Generator().manual_seed(self.seed_)
        module = _network(torch, int(self.hidden_units))
        with torch.no_grad():  # PyTorch's default init, drawn from the local generator
            for layer in module[::2]:
                bound = 1.0 / float(np.sqrt(layer.in_features))
                layer.weight.uniform_(-bound, bound, generator=generator)
                layer.bias.uniform_(-bound, bound, generator=generator)
        optimiser = torch.optim.Adam(module.parameters(), lr=float(self.learning_rate))
        loss_fn = torch.nn.BCEWithLogitsLoss()
        history: dict[str, list[float]] = {"train_loss": [], "val_loss": []}
        n, size, epochs = len(labels), int(self.batch_size), int(self.epochs)
        for epoch in range(epochs):
            module.train()
            order = torch.randperm(n, generator=generator)
            total = 0.0
            for start in range(0, n, size):
                batch = order[start : start + size]
                optimiser.zero_grad()
                loss = loss_fn(module(inputs[batch]), labels[batch])
                loss.backward()
                optimiser.step()
                total += loss.item() * len(batch)
            history["train_loss"].append(total / n)
            if val is not None:
                module.eval()
                with torch.no_grad():
                    history["val_loss"].append(float(loss_fn(module(val[0]), val[1])))
            if progress is not None:
                progress(epoch + 1, epochs)
        module.eval()
        self.module_ = module
        self.history_ = history
        return self

    # ------------------------------------------------------------------------------ predict
    def _check_fitted(self) -> None:
        if not hasattr(self, "module_"):
            raise LearnError("this FNNClassifier is not fitted; call fit(X, y) or load_fnn(DIR)")

    def predict_proba(self, X: Any, *, origin: str = "X") -> np.ndarray:
        """(n, 2) float64: probability of ``classes_[0]`` (failure), ``classes_[1]`` (success).

        ``origin`` names ``X`` in the LearnError of a value too large for the network.
        """
        self._check_fitted()
        torch = import_torch()
        inputs = self._inputs(X, origin)
        with torch.no_grad():
            logits = self.module_(torch.from_numpy(inputs))
            p = torch.sigmoid(logits).numpy().astype(np.float64).reshape(-1)
        return np.column_stack([1.0 - p, p])

    def outside_training_range(self, X: Any) -> list[str]:
        """The inputs of ``X`` with values outside the training rows' range, as lines such as
        ``"x = 0.3 (trained on -1.5 .. -0.8)"`` (empty when every value is inside)."""
        self._check_fitted()
        frame = _features(X)
        return _outside(frame, self.feature_low_, self.feature_high_, "trained on", rows=False)

    def range_warnings(self, X: Any) -> list[str]:
        """One warning line when rows of ``X`` leave the training rows' range (the prediction
        extrapolates) and one when they leave the paper's ranges
        (:data:`~grasplens.learn.fnn_data.FNN_RANGES`: fine for your own units, a surprise
        otherwise); each names every input concerned, its first value outside, the row when
        ``X`` has several and the range. Empty when every value is inside both."""
        self._check_fitted()
        frame = _features(X)
        lines = []
        trained = _outside(frame, self.feature_low_, self.feature_high_, "trained on")
        if trained:
            lines.append("outside the training data, the prediction extrapolates: "
                         + "; ".join(trained))  # fmt: skip
        low = np.array([FNN_RANGES[c][0] for c in NUMERIC_FEATURES])
        high = np.array([FNN_RANGES[c][1] for c in NUMERIC_FEATURES])
        paper = _outside(frame, low, high, "the paper:")
        if paper:
            lines.append("outside the paper's ranges: " + "; ".join(paper) + "; fine for a model "
                         "trained in your own units, else check the units (an angle in "
                         "degrees, say)")  # fmt: skip
        return lines

    def predict(self, X: Any) -> np.ndarray:
        """(n,) the class of each row: ``classes_[1]`` where its probability is >= 0.5."""
        return self.classes_[(self.predict_proba(X)[:, 1] >= 0.5).astype(int)]

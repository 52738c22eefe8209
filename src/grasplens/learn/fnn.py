"""Seed 003's feed-forward network: success probability from how the gripper is used.

:class:`FNNClassifier` is a scikit-learn estimator around a small PyTorch network: inputs x, y,
force, angle (standardised with the training rows' mean and deviation) and the object type
one-hot (4), i.e. 8 inputs; two hidden layers of 64 ReLU units; one sigmoid output, the
probability of success. It is trained with binary cross-entropy and Adam (lr 0.001) for 1000
epochs of shuffled mini-batches. :func:`save_fnn` writes a model folder as a PyTorch
``state_dict`` (tensors only) plus a JSON document; :func:`load_fnn` reads it back with
``torch.load(weights_only=True)``, so a model file cannot run code. Not for data loading (see
:mod:`grasplens.learn.fnn_data`) or the comparison with baselines (see
:mod:`grasplens.learn.fnn_study`).

torch is an optional extra, imported only when a network is built or loaded.
"""

from __future__ import annotations

import json
import pickle
import warnings
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from sklearn.base import BaseEstimator, ClassifierMixin

from grasplens._files import atomic_writer, write_atomic
from grasplens.errors import LearnError
from grasplens.learn.fnn_data import (
    FNN_FEATURES,
    NUMERIC_FEATURES,
    OBJECT_TYPES,
    check_fnn_features,
)

__all__ = [
    "FNN_FORMAT",
    "FNNClassifier",
    "MODEL_JSON",
    "MODEL_PT",
    "N_INPUTS",
    "import_torch",
    "load_fnn",
    "save_fnn",
]

#: Inputs of the network: the 4 standardised numbers and the 4 one-hot object types.
N_INPUTS = len(NUMERIC_FEATURES) + len(OBJECT_TYPES)
MODEL_PT = "model.pt"
MODEL_JSON = "model.json"
FNN_FORMAT = "grasplens.fnn/1"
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
    def _inputs(self, X: Any) -> np.ndarray:
        """(n, 8) float32: standardised x, y, force, angle then the one-hot object type."""
        frame = _features(X)
        numbers = frame[list(NUMERIC_FEATURES)].to_numpy(dtype=float)
        scaled = (numbers - self.scaler_mean_) / self.scaler_scale_
        one_hot = np.eye(len(OBJECT_TYPES))[frame["object_type"].to_numpy(dtype=int)]
        return np.hstack([scaled, one_hot]).astype(np.float32)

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

    def predict_proba(self, X: Any) -> np.ndarray:
        """(n, 2) float64: probability of ``classes_[0]`` (failure), ``classes_[1]`` (success)."""
        self._check_fitted()
        torch = import_torch()
        with torch.no_grad():
            logits = self.module_(torch.from_numpy(self._inputs(X)))
            p = torch.sigmoid(logits).numpy().astype(np.float64).reshape(-1)
        return np.column_stack([1.0 - p, p])

    def predict(self, X: Any) -> np.ndarray:
        """(n,) the class of each row: ``classes_[1]`` where its probability is >= 0.5."""
        return self.classes_[(self.predict_proba(X)[:, 1] >= 0.5).astype(int)]


# ------------------------------------------------------------------------------- persistence
def save_fnn(model: FNNClassifier, directory: str | Path) -> Path:
    """Write fitted ``model`` to ``directory`` (created): ``model.pt`` and ``model.json``.

    ``model.pt`` is the network's ``state_dict`` (``torch.save`` of a dict of tensors);
    ``model.json`` holds the format tag, feature names, object types, scaling, training
    settings, classes, history and the versions that wrote it. Each file is replaced atomically.
    """
    model._check_fitted()
    torch = import_torch()
    directory = Path(directory)
    from importlib.metadata import PackageNotFoundError, version

    try:
        grasplens_version = version("grasplens")
    except PackageNotFoundError:
        grasplens_version = "unknown"
    document = {
        "format": FNN_FORMAT,
        "features": list(FNN_FEATURES),
        "object_types": list(OBJECT_TYPES),
        "scaling": {
            "columns": list(NUMERIC_FEATURES),
            "mean": [float(v) for v in model.scaler_mean_],
            "scale": [float(v) for v in model.scaler_scale_],
        },
        "settings": {
            "epochs": int(model.epochs),
            "batch_size": int(model.batch_size),
            "learning_rate": float(model.learning_rate),
            "hidden_units": int(model.hidden_units),
            "random_state": None if model.random_state is None else int(model.random_state),
            "seed": int(model.seed_),
            "dtype": "float32",
        },
        "classes": np.asarray(model.classes_).tolist(),
        "history": {k: [float(v) for v in vals] for k, vals in model.history_.items()},
        "versions": {
            "grasplens": grasplens_version,
            "torch": torch.__version__,
            "numpy": np.__version__,
        },  # fmt: skip
    }
    try:
        directory.mkdir(parents=True, exist_ok=True)
        state = {k: v.detach().clone() for k, v in model.module_.state_dict().items()}
        with atomic_writer(directory / MODEL_PT) as handle:
            torch.save(state, handle)
        write_atomic(directory / MODEL_JSON, json.dumps(document, indent=2))
    except OSError as exc:
        raise LearnError(f"cannot save the network to '{directory}': {exc}") from exc
    return directory


def _field(document: Mapping[str, Any], path: Path, key: str, kind: type | tuple[type, ...]) -> Any:
    keys = key.split(".")
    value: Any = document
    for part in keys:
        if not isinstance(value, Mapping) or part not in value:
            raise LearnError(
                f"'{path}' lacks '{key}'; expected the fields save_fnn writes (retrain with "
                "`grasplens train-fnn`)"
            )
        value = value[part]
    kinds = kind if isinstance(kind, tuple) else (kind,)
    if not isinstance(value, kinds) or (isinstance(value, bool) and bool not in kinds):
        names = " or ".join(k.__name__ for k in kinds)
        raise LearnError(f"'{path}': '{key}' is {value!r}; expected {names}")
    return value


def _numbers_field(document: Mapping[str, Any], path: Path, key: str, n: int) -> np.ndarray:
    values = _field(document, path, key, list)
    if len(values) != n or not all(
        isinstance(v, (int, float)) and not isinstance(v, bool) for v in values
    ):
        raise LearnError(f"'{path}': '{key}' is {values!r}; expected {n} numbers")
    array = np.asarray(values, dtype=float)
    if not np.isfinite(array).all():
        raise LearnError(f"'{path}': '{key}' is {values!r}; expected finite numbers")
    return array


def _read_document(path: Path) -> dict[str, Any]:
    try:
        document = json.loads(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise LearnError(
            f"cannot read '{path}': {exc.strerror or exc}; expected a model folder written by "
            "`grasplens train-fnn`"
        ) from exc
    except ValueError as exc:
        raise LearnError(f"'{path}' is not valid JSON: {exc}") from exc
    if not isinstance(document, dict) or document.get("format") != FNN_FORMAT:
        found = document.get("format") if isinstance(document, dict) else type(document).__name__
        raise LearnError(f"'{path}' has format {found!r}; expected {FNN_FORMAT!r}")
    for key, expected in (("features", FNN_FEATURES), ("object_types", OBJECT_TYPES)):
        if _field(document, path, key, list) != list(expected):
            raise LearnError(f"'{path}': '{key}' is {document[key]!r}; expected {list(expected)!r}")
    return document


def _unpickler_reason(exc: Exception) -> str:
    """What torch's weights-only unpickler refused (its message also advises an unsafe reload)."""
    text = str(exc)
    _, found, rest = text.partition("WeightsUnpickler error:")
    lines = [line.strip() for line in rest.splitlines() if line.strip()]
    # Its first sentence only: the rest tells how to allowlist the refused global.
    return f"weights-only unpickler: {lines[0].split('. ')[0]}" if found and lines else "refused"


def _read_state(path: Path, torch: Any, hidden_units: int) -> dict[str, Any]:
    try:
        with warnings.catch_warnings():  # torch's note on a foreign pickle protocol; refused below
            warnings.filterwarnings("ignore", message="Detected pickle protocol")
            state = torch.load(path, map_location="cpu", weights_only=True)
    except pickle.UnpicklingError as exc:
        raise LearnError(
            f"'{path}' is not a state_dict of tensors and was refused unread "
            f"({_unpickler_reason(exc)}); load only models you trained, or retrain with "
            "`grasplens train-fnn`"
        ) from exc
    except (OSError, RuntimeError, EOFError, ValueError) as exc:
        reason = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise LearnError(
            f"cannot read '{path}': {reason}; "
            "expected a state_dict written by `grasplens train-fnn`"
        ) from exc
    expected = _expected_shapes(hidden_units)
    if not isinstance(state, dict) or set(state) != set(expected):
        found = sorted(state) if isinstance(state, dict) else type(state).__name__
        raise LearnError(
            f"'{path}' holds the tensors {found}; expected {sorted(expected)} (2 hidden layers of "
            f"{hidden_units})"
        )
    for name, shape in expected.items():
        tensor = state[name]
        if not isinstance(tensor, torch.Tensor) or tuple(tensor.shape) != shape:
            got = tuple(tensor.shape) if isinstance(tensor, torch.Tensor) else type(tensor).__name__
            raise LearnError(f"'{path}': tensor '{name}' has shape {got}; expected {shape}")
        if not torch.isfinite(tensor).all():
            raise LearnError(f"'{path}': tensor '{name}' holds non-finite values; expected weights")
    return state


def load_fnn(directory: str | Path) -> FNNClassifier:
    """Read a model folder written by :func:`save_fnn`; it predicts exactly as the saved model.

    Raises
    ------
    LearnError
        A file is missing or unreadable, ``model.json`` lacks a field or has a wrong value, or
        ``model.pt`` holds anything but the expected tensors (a pickle that would build other
        objects is refused by ``weights_only=True`` before anything in it runs).
    """
    torch = import_torch()
    directory = Path(directory)
    json_path, pt_path = directory / MODEL_JSON, directory / MODEL_PT
    document = _read_document(json_path)
    settings = {
        key: _field(document, json_path, f"settings.{key}", kind)
        for key, kind in (("epochs", int), ("batch_size", int), ("learning_rate", (int, float)),
                          ("hidden_units", int), ("seed", int))
    }  # fmt: skip
    if settings["hidden_units"] < 1:
        raise LearnError(f"'{json_path}': 'settings.hidden_units' is "
                         f"{settings['hidden_units']!r}; expected an integer >= 1")  # fmt: skip
    random_state = document["settings"].get("random_state")
    classes = _field(document, json_path, "classes", list)
    if len(classes) != 2 or set(classes) != {0, 1}:
        raise LearnError(
            f"'{json_path}': 'classes' is {classes!r}; expected [false, true] or [0, 1]"
        )
    mean = _numbers_field(document, json_path, "scaling.mean", len(NUMERIC_FEATURES))
    scale = _numbers_field(document, json_path, "scaling.scale", len(NUMERIC_FEATURES))
    if (scale <= 0).any():
        raise LearnError(f"'{json_path}': 'scaling.scale' is {scale.tolist()}; expected all > 0")
    history = _field(document, json_path, "history", dict)
    state = _read_state(pt_path, torch, settings["hidden_units"])
    model = FNNClassifier(
        epochs=settings["epochs"], batch_size=settings["batch_size"],
        learning_rate=float(settings["learning_rate"]), hidden_units=settings["hidden_units"],
        random_state=random_state if isinstance(random_state, int) else None,
    )  # fmt: skip
    module = _network(torch, settings["hidden_units"])
    module.load_state_dict(state)
    module.eval()
    model.module_ = module
    model.classes_ = np.asarray(classes)
    model.n_features_in_ = len(FNN_FEATURES)
    model.scaler_mean_, model.scaler_scale_ = mean, scale
    model.seed_ = settings["seed"]
    model.history_ = {k: [float(v) for v in history.get(k, [])] for k in ("train_loss", "val_loss")}
    return model

"""Saving and loading seed 003's network: a model folder that cannot run code when loaded.

:func:`save_fnn` writes ``model.pt``, the network's PyTorch ``state_dict`` (a dict of tensors),
and ``model.json`` (format tag, feature names, object types, scaling and training range,
training settings, classes, loss history, versions); each file is replaced atomically.
:func:`load_fnn` reads ``model.pt`` with ``torch.load(weights_only=True)``, which refuses any
pickled object other than tensors before it is built, and checks every field of
``model.json`` and every tensor's name and shape against the architecture. The model itself is
:mod:`grasplens.learn.fnn`.
"""

from __future__ import annotations

import json
import pickle
import warnings
import zipfile
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from grasplens._files import atomic_writer, write_atomic
from grasplens.errors import LearnError
from grasplens.learn.fnn import FNNClassifier, _expected_shapes, _network, import_torch
from grasplens.learn.fnn_data import FNN_FEATURES, NUMERIC_FEATURES, OBJECT_TYPES
from grasplens.learn.limits import (
    MAX_MODEL_FILE_BYTES,
    check_file_size,
    check_zip_members,
    parse_json_limited,
)

__all__ = ["FNN_FORMAT", "MAX_FNN_JSON_BYTES", "MODEL_JSON", "MODEL_PT", "load_fnn", "save_fnn"]

MODEL_PT = "model.pt"
MODEL_JSON = "model.json"
FNN_FORMAT = "grasplens.fnn/1"
#: Largest model.json read: 64 MiB (its loss history for 10^6 epochs is about 40 MiB; the
#: paper's 1000 epochs write 50 KiB).
MAX_FNN_JSON_BYTES = 64 * 1024**2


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
            "low": [float(v) for v in model.feature_low_],
            "high": [float(v) for v in model.feature_high_],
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
    hint = "expected a model folder written by `grasplens train-fnn`"
    check_file_size(path, MAX_FNN_JSON_BYTES, "MAX_FNN_JSON_BYTES", "model document")
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise LearnError(f"cannot read '{path}': {exc.strerror or exc}; {hint}") from exc
    document = parse_json_limited(data, f"'{path}'")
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


def _check_archive(path: Path) -> None:
    """Refuse ``model.pt`` before torch reads it when it is larger than
    :data:`~grasplens.learn.limits.MAX_MODEL_FILE_BYTES` or, as the zip archive ``torch.save``
    writes, has too many or too large members (torch would inflate them into memory)."""
    check_file_size(path, MAX_MODEL_FILE_BYTES, "MAX_MODEL_FILE_BYTES", "network weights")
    try:
        is_zip = zipfile.is_zipfile(path)
    except OSError:
        return  # torch.load says why it cannot be read
    if not is_zip:
        return
    try:
        with zipfile.ZipFile(path) as archive:
            check_zip_members(path, archive, what="network weights")
    except (zipfile.BadZipFile, OSError, EOFError) as exc:
        raise LearnError(
            f"cannot read '{path}': {exc}; expected a state_dict written by `grasplens train-fnn`"
        ) from exc


def _read_state(path: Path, torch: Any, hidden_units: int) -> dict[str, Any]:
    _check_archive(path)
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
    low = _numbers_field(document, json_path, "scaling.low", len(NUMERIC_FEATURES))
    high = _numbers_field(document, json_path, "scaling.high", len(NUMERIC_FEATURES))
    if (low > high).any():
        raise LearnError(f"'{json_path}': 'scaling.low' {low.tolist()} exceeds 'scaling.high' "
                         f"{high.tolist()}; expected low <= high")  # fmt: skip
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
    model.feature_low_, model.feature_high_ = low, high
    model.seed_ = settings["seed"]
    model.history_ = {k: [float(v) for v in history.get(k, [])] for k in ("train_loss", "val_loss")}
    return model

"""Save and load fitted classifiers without unpickling untrusted files.

Models go to skops files (``skops.io``): loading lists the types a file would build and refuses
any outside scikit-learn, NumPy and :mod:`grasplens.learn`, so a file cannot run arbitrary code.
The metric-sum classifier can also be written as a small JSON document (threshold, features,
calibration), readable by anyone. Not for training (see :mod:`grasplens.learn.evaluation`).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import skops.io as sio

from grasplens.errors import LearnError
from grasplens.learn.threshold import MetricSumClassifier

__all__ = [
    "JSON_FORMAT",
    "TRUSTED_PREFIXES",
    "load_model",
    "load_threshold_json",
    "save_model",
    "save_threshold_json",
    "threshold_from_dict",
    "threshold_to_dict",
]

#: A type a skops file may build is trusted when its dotted name starts with one of these.
TRUSTED_PREFIXES: tuple[str, ...] = ("sklearn.", "numpy.", "grasplens.learn.")
JSON_FORMAT = "grasplens.metric_sum_classifier/1"


def save_model(model: Any, path: str | Path) -> Path:
    """Write fitted ``model`` to ``path`` as a skops file (``.skops`` by convention).

    A path ending in ``.json`` writes the JSON form instead (metric-sum classifier only).
    """
    path = Path(path)
    if path.suffix.lower() == ".json":
        return save_threshold_json(model, path)
    try:
        sio.dump(model, path)
    except (OSError, TypeError, ValueError) as exc:
        raise LearnError(f"cannot save {type(model).__name__} to '{path}': {exc}") from exc
    return path


def load_model(path: str | Path) -> Any:
    """Read a model written by :func:`save_model`.

    Raises
    ------
    LearnError
        The file is missing or unreadable, or it would build a type outside
        :data:`TRUSTED_PREFIXES` (named in the message).
    """
    path = Path(path)
    if path.suffix.lower() == ".json":
        return load_threshold_json(path)
    try:
        untrusted = sio.get_untrusted_types(file=path)
    except Exception as exc:  # skops raises zipfile, JSON and key errors on a bad file
        raise LearnError(f"'{path}' is not a readable skops model file: {exc}") from exc
    refused = [t for t in untrusted if not t.startswith(TRUSTED_PREFIXES)]
    if refused:
        raise LearnError(
            f"'{path}' would build types outside {list(TRUSTED_PREFIXES)}: {refused}; "
            "refusing to load it"
        )
    try:
        return sio.load(path, trusted=untrusted)
    except Exception as exc:
        raise LearnError(f"cannot load model from '{path}': {exc}") from exc


def threshold_to_dict(model: MetricSumClassifier) -> dict[str, Any]:
    """JSON-ready description of a fitted :class:`MetricSumClassifier`."""
    if not isinstance(model, MetricSumClassifier) or not hasattr(model, "threshold_"):
        raise LearnError(
            f"only a fitted MetricSumClassifier has a JSON form; got {type(model).__name__}"
        )
    names = getattr(model, "feature_names_in_", None)
    return {
        "format": JSON_FORMAT,
        "features": None if model.features is None else list(model.features),
        "features_added": list(model.features_),
        "feature_names_in": None if names is None else [str(n) for n in names],
        "n_features_in": int(model.n_features_in_),
        "classes": np.asarray(model.classes_).tolist(),
        "threshold": float(model.threshold_),
        "gmean": float(model.gmean_),
        "calibration": {
            "coef": float(model.calibration_coef_),
            "intercept": float(model.calibration_intercept_),
        },
    }


def threshold_from_dict(data: dict[str, Any]) -> MetricSumClassifier:
    """Rebuild the fitted classifier described by :func:`threshold_to_dict`."""
    if not isinstance(data, dict) or data.get("format") != JSON_FORMAT:
        found = data.get("format") if isinstance(data, dict) else type(data).__name__
        raise LearnError(
            f"not a metric-sum classifier document: format {found!r}, expected {JSON_FORMAT!r}"
        )
    try:
        model = MetricSumClassifier(features=data["features"])
        model.classes_ = np.asarray(data["classes"])
        model.n_features_in_ = int(data["n_features_in"])
        if data["feature_names_in"] is not None:
            model.feature_names_in_ = np.asarray(data["feature_names_in"], dtype=object)
        model.features_ = tuple(data["features_added"])
        model.threshold_ = float(data["threshold"])
        model.gmean_ = float(data["gmean"])
        model.calibration_coef_ = float(data["calibration"]["coef"])
        model.calibration_intercept_ = float(data["calibration"]["intercept"])
    except (KeyError, TypeError, ValueError) as exc:
        raise LearnError(
            f"metric-sum classifier document is incomplete or malformed: {exc!r}; expected the "
            "fields threshold_to_dict writes"
        ) from exc
    return model


def save_threshold_json(model: MetricSumClassifier, path: str | Path) -> Path:
    """Write a fitted :class:`MetricSumClassifier` to ``path`` as JSON."""
    path = Path(path)
    try:
        path.write_text(json.dumps(threshold_to_dict(model), indent=2))
    except OSError as exc:
        raise LearnError(f"cannot write '{path}': {exc}") from exc
    return path


def load_threshold_json(path: str | Path) -> MetricSumClassifier:
    """Read a classifier written by :func:`save_threshold_json`."""
    path = Path(path)
    try:
        data = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise LearnError(f"cannot read metric-sum classifier JSON '{path}': {exc}") from exc
    try:
        return threshold_from_dict(data)
    except LearnError as exc:  # the document's own error does not know the file's name
        raise LearnError(f"'{path}': {exc}") from exc.__cause__

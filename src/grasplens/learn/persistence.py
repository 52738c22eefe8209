"""Save and load fitted classifiers without running code from the file.

Models go to skops files (``skops.io``). Before a skops file is loaded, its ``schema.json`` is read
as plain JSON and every node in it is checked against :data:`ALLOWED_NODES`, the exact
(skops loader, class) pairs that the models ``grasplens train`` writes contain. Anything else, in
particular a function, a method or a class built by calling a constructor with arguments from the
file, is refused, so a crafted file cannot run code. The metric-sum classifier can also be
written as a small JSON document (threshold, features, calibration), readable by anyone. Not for
training (see :mod:`grasplens.learn.evaluation`).
"""

from __future__ import annotations

import io
import json
import zipfile
from collections.abc import Mapping
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np
import skops.io as sio

from grasplens._files import atomic_writer, write_atomic
from grasplens.errors import LearnError
from grasplens.learn.limits import (
    MAX_MODEL_FILE_BYTES,
    MAX_SCHEMA_BYTES,
    check_file_size,
    check_zip_members,
    parse_json_limited,
    read_json_limited,
)
from grasplens.learn.threshold import MetricSumClassifier

__all__ = [
    "ALLOWED_NODES",
    "ALLOWED_TYPES",
    "JSON_FORMAT",
    "MAX_THRESHOLD_JSON_BYTES",
    "load_model",
    "load_threshold_json",
    "model_file_nodes",
    "save_model",
    "save_threshold_json",
    "threshold_from_dict",
    "threshold_to_dict",
]

#: skops loader → the dotted class names a node of that loader may name in a grasplens model.
#: Exactly what the models of :data:`grasplens.learn.models.MODELS`, fitted, contain (checked by
#: tests/learn/test_persistence.py). ``ObjectNode`` makes an instance without calling its
#: constructor and sets its attributes; ``TreeNode`` calls ``Tree(*args)`` and so allows only
#: scikit-learn's tree; ``NdArrayNode`` reads arrays with ``allow_pickle=False``. Loaders that
#: import a function (``FunctionNode``), bind a method (``MethodNode``, ``OperatorFuncNode``) or
#: call a class with arguments from the file (``ConstructorFromReduceNode``, other reduce nodes)
#: are absent on purpose.
ALLOWED_NODES: Mapping[str, frozenset[str]] = MappingProxyType(
    {
        "ObjectNode": frozenset(
            {
                "grasplens.learn.threshold.MetricSumClassifier",
                "sklearn.calibration.CalibratedClassifierCV",
                "sklearn.calibration._CalibratedClassifier",
                "sklearn.calibration._SigmoidCalibration",
                "sklearn.ensemble._forest.RandomForestClassifier",
                "sklearn.pipeline.Pipeline",
                "sklearn.preprocessing._data.StandardScaler",
                "sklearn.svm._classes.SVC",
                "sklearn.tree._classes.DecisionTreeClassifier",
            }
        ),
        "TreeNode": frozenset({"sklearn.tree._tree.Tree"}),
        "NdArrayNode": frozenset({"numpy.ndarray", "numpy.float64", "numpy.int64"}),
        "DictNode": frozenset({"builtins.dict"}),
        "ListNode": frozenset({"builtins.list"}),
        "TupleNode": frozenset({"builtins.tuple"}),
        "JsonNode": frozenset({"builtins.str"}),
        "TypeNode": frozenset({"builtins.str"}),  # the key type of a dict's keys
    }
)
#: Every class named in :data:`ALLOWED_NODES`: the exact list skops is told to trust.
ALLOWED_TYPES: frozenset[str] = frozenset().union(*ALLOWED_NODES.values())
JSON_FORMAT = "grasplens.metric_sum_classifier/1"
#: Largest metric-sum classifier JSON read (``grasplens train`` writes about 1 KiB).
MAX_THRESHOLD_JSON_BYTES = 1024**2
_SCHEMA = "schema.json"


def save_model(model: Any, path: str | Path) -> Path:
    """Write fitted ``model`` to ``path`` as a skops file (``.skops`` by convention).

    A path ending in ``.json`` writes the JSON form instead (metric-sum classifier only). The
    file is replaced atomically: a failed or killed save leaves the previous model whole.
    """
    path = Path(path)
    if path.suffix.lower() == ".json":
        return save_threshold_json(model, path)
    try:
        with atomic_writer(path) as handle:
            sio.dump(model, handle)
    except (OSError, TypeError, ValueError) as exc:
        raise LearnError(f"cannot save {type(model).__name__} to '{path}': {exc}") from exc
    return path


def _read_schema(path: Path, data: bytes) -> Any:
    """The parsed ``schema.json`` of the skops file ``path`` whose bytes are ``data``.

    The archive's members (count, uncompressed sizes) and ``schema.json``'s size, nesting and
    number of arrays/objects are checked against :mod:`grasplens.learn.limits` before it is
    parsed.
    """
    expected = "expected a .skops file written by `grasplens train`"
    try:
        archive = zipfile.ZipFile(io.BytesIO(data))
    except (zipfile.BadZipFile, OSError, EOFError, ValueError) as exc:
        raise LearnError(
            f"model file '{path}' is not a readable skops model file (not a zip archive: {exc}); "
            f"{expected}"
        ) from exc
    with archive:
        check_zip_members(path, archive, limits={_SCHEMA: (MAX_SCHEMA_BYTES, "MAX_SCHEMA_BYTES")})
        raw = _read_member(path, archive, expected)
    try:
        schema = parse_json_limited(raw, _SCHEMA)
    except LearnError as exc:
        raise LearnError(
            f"model file '{path}' is not a readable skops model file ({exc}); {expected}"
        ) from exc
    if not isinstance(schema, dict) or "__loader__" not in schema:
        raise LearnError(
            f"model file '{path}' is not a readable skops model file ({_SCHEMA} holds no skops "
            f"object); {expected}"
        )
    return schema


def _read_member(path: Path, archive: zipfile.ZipFile, expected: str) -> bytes:
    """The bytes of ``schema.json`` in the skops file ``path``."""
    try:
        return archive.read(_SCHEMA)
    except zipfile.BadZipFile as exc:
        raise LearnError(
            f"model file '{path}' is not a readable skops model file (not a zip archive: {exc}); "
            f"{expected}"
        ) from exc
    except KeyError as exc:
        raise LearnError(
            f"model file '{path}' is not a readable skops model file (no {_SCHEMA} inside); "
            f"{expected}"
        ) from exc
    except (OSError, EOFError, ValueError, NotImplementedError) as exc:  # a damaged member
        raise LearnError(
            f"model file '{path}' is not a readable skops model file (cannot read {_SCHEMA}: "
            f"{exc}); {expected}"
        ) from exc


def _schema_nodes(schema: Any) -> set[tuple[str, str]]:
    """``(loader, module.class)`` of every node (a JSON object with ``__loader__``) in ``schema``.

    Every JSON object is visited, not only those skops would reach, and iteratively, so a deeply
    nested file cannot exhaust the stack. A name that is not a string is given as its repr, which
    no allowed name equals.
    """
    nodes: set[tuple[str, str]] = set()
    stack = [schema]
    while stack:
        item = stack.pop()
        if isinstance(item, dict):
            if "__loader__" in item:
                loader, module, name = (
                    item.get(k) for k in ("__loader__", "__module__", "__class__")
                )
                loader = loader if isinstance(loader, str) else repr(loader)
                if isinstance(module, str) and isinstance(name, str):
                    nodes.add((loader, f"{module}.{name}"))
                else:
                    nodes.add((loader, f"{module!r}.{name!r}"))
            stack.extend(item.values())
        elif isinstance(item, list):
            stack.extend(item)
    return nodes


def model_file_nodes(path: str | Path) -> frozenset[tuple[str, str]]:
    """The ``(skops loader, dotted class name)`` of every node in the skops file ``path``.

    Read from the file's ``schema.json`` as plain JSON: nothing is imported or built, so this is
    safe on any file. :func:`load_model` accepts a file only if each pair is in
    :data:`ALLOWED_NODES`.

    Raises
    ------
    LearnError
        The file cannot be read, is not a zip archive, or has no valid ``schema.json``.
    """
    path = Path(path)
    return frozenset(_schema_nodes(_read_schema(path, _read_bytes(path))))


def _read_bytes(path: Path) -> bytes:
    check_file_size(path, MAX_MODEL_FILE_BYTES, "MAX_MODEL_FILE_BYTES", "model file")
    try:
        return path.read_bytes()
    except IsADirectoryError:
        raise LearnError(
            f"model file '{path}' is a folder; expected a .skops or .json file written by "
            "`grasplens train`"
        ) from None
    except OSError as exc:
        raise LearnError(
            f"cannot read model file '{path}': {exc.strerror or exc}; expected a .skops or .json "
            "file written by `grasplens train`"
        ) from exc


def _refuse_foreign_nodes(path: Path, nodes: set[tuple[str, str]]) -> None:
    refused = sorted(
        (name, loader) for loader, name in nodes if name not in ALLOWED_NODES.get(loader, ())
    )
    if refused:
        name, loader = refused[0]
        more = f" (and {len(refused) - 1} more)" if len(refused) > 1 else ""
        raise LearnError(
            f"model file '{path}' contains type '{name}' (skops {loader}){more}, which is not "
            "allowed in a grasplens model; only the classes `grasplens train` writes are (see "
            "grasplens.learn.persistence.ALLOWED_NODES): load only models you trained, or "
            "retrain with `grasplens train`"
        )


def load_model(path: str | Path) -> Any:
    """Read a model written by :func:`save_model`.

    A skops file is checked before anything in it is built: every node of its ``schema.json``
    must be one of :data:`ALLOWED_NODES`. The file is read once, so the bytes checked are the
    bytes loaded.

    Raises
    ------
    LearnError
        The file is missing or unreadable, is not a skops file, or holds a node outside
        :data:`ALLOWED_NODES` (the first such type is named in the message).
    """
    path = Path(path)
    if path.suffix.lower() == ".json":
        return load_threshold_json(path)
    data = _read_bytes(path)
    _refuse_foreign_nodes(path, _schema_nodes(_read_schema(path, data)))
    try:
        return sio.loads(data, trusted=sorted(ALLOWED_TYPES))
    except Exception as exc:  # skops raises zipfile, JSON, key and numpy errors on a bad file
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
    """Write a fitted :class:`MetricSumClassifier` to ``path`` as JSON (replaced atomically)."""
    path = Path(path)
    document = json.dumps(threshold_to_dict(model), indent=2)
    try:
        write_atomic(path, document)
    except OSError as exc:
        raise LearnError(f"cannot write '{path}': {exc}") from exc
    return path


def load_threshold_json(path: str | Path) -> MetricSumClassifier:
    """Read a classifier written by :func:`save_threshold_json`."""
    path = Path(path)
    data = read_json_limited(
        path, MAX_THRESHOLD_JSON_BYTES, "MAX_THRESHOLD_JSON_BYTES", "metric-sum classifier JSON"
    )
    try:
        return threshold_from_dict(data)
    except LearnError as exc:  # the document's own error does not know the file's name
        raise LearnError(f"'{path}': {exc}") from exc.__cause__

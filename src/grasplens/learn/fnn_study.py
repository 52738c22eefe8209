"""Seed 003's study: the feed-forward network beside two scikit-learn baselines, and the best
settings it predicts.

:func:`run_study` draws the paper's 7:3 split of a checked table once and fits, on the same
training rows, :class:`~grasplens.learn.fnn.FNNClassifier`, a logistic regression and gradient
boosting; each is scored on the test rows by accuracy, the mean squared error of its
probabilities (the Brier score, the paper's "MSE 0.073"), AUC and a 10-bin reliability curve.
:func:`best_settings` ranks a grid over the training data's ranges by a model's predicted
success (the paper's Table 2). Not for drawing (see :mod:`grasplens.report.fnn`) or saving the
network (see :mod:`grasplens.learn.fnn_files`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from sklearn.calibration import calibration_curve
from sklearn.ensemble import GradientBoostingClassifier
from sklearn.linear_model import LogisticRegression
from sklearn.metrics import accuracy_score, brier_score_loss, roc_auc_score
from sklearn.pipeline import Pipeline, make_pipeline
from sklearn.preprocessing import FunctionTransformer, StandardScaler

from grasplens.errors import LearnError
from grasplens.learn.fnn import FNNClassifier
from grasplens.learn.fnn_data import (
    FNN_FEATURES,
    FNN_LABEL,
    FNN_RANGES,
    NUMERIC_FEATURES,
    OBJECT_TYPES,
    check_fnn_features,
    load_fnn_table,
    object_type_code,
    split_fnn_table,
)

__all__ = [
    "CALIBRATION_BINS",
    "DEFAULT_GRID",
    "PAPER_ACCURACY",
    "PAPER_MSE",
    "STUDY_MODELS",
    "FnnStudy",
    "SettingsGrid",
    "baseline_models",
    "best_settings",
    "run_study",
]

#: The study's models, in the order of its tables.
STUDY_MODELS: tuple[str, ...] = ("fnn", "logistic", "gradient_boosting")
#: The paper's test accuracy and mean squared error of the probabilities.
PAPER_ACCURACY = 0.892
PAPER_MSE = 0.073
CALIBRATION_BINS = 10


def _checked(X: Any) -> pd.DataFrame:
    if not isinstance(X, pd.DataFrame):
        X = pd.DataFrame(np.asarray(X, dtype=float), columns=list(FNN_FEATURES))
    return check_fnn_features(X, origin="X", ranges=False)


def _one_hot_design(X: Any) -> np.ndarray:
    """(n, 8) float: x, y, force, angle then the object type one-hot (for the linear model)."""
    frame = _checked(X)
    one_hot = np.eye(len(OBJECT_TYPES))[frame["object_type"].to_numpy(dtype=int)]
    return np.hstack([frame[list(NUMERIC_FEATURES)].to_numpy(dtype=float), one_hot])


def _coded_design(X: Any) -> np.ndarray:
    """(n, 5) float: the features with the object type as its code (trees split on it)."""
    return _checked(X).to_numpy(dtype=float)


def baseline_models(seed: int = 0) -> dict[str, Pipeline]:
    """The unfitted baselines; each takes the same X as the network (DataFrame or (n, 5)).

    ``logistic``: one-hot types, every column standardised, ``LogisticRegression``;
    ``gradient_boosting``: scikit-learn's ``GradientBoostingClassifier`` (defaults) on the 5
    features with the type as its code.
    """
    return {
        "logistic": make_pipeline(
            FunctionTransformer(_one_hot_design),
            StandardScaler(),
            LogisticRegression(max_iter=1000),
        ),
        "gradient_boosting": make_pipeline(
            FunctionTransformer(_coded_design), GradientBoostingClassifier(random_state=seed)
        ),
    }


@dataclass(frozen=True)
class SettingsGrid:
    """The settings :func:`best_settings` ranks: every combination of these values (paper units).

    x : positions in [-1.5, -0.8]; y : in [-1.5, -0.5]; force : levels 1..10; angle : rad in
    [0, 3]. The default, :data:`DEFAULT_GRID`, has 15 x 21 x 10 x 31 = 97,650 settings per type.
    """

    x: tuple[float, ...] = tuple(np.linspace(*FNN_RANGES["x"], 15).round(6))
    y: tuple[float, ...] = tuple(np.linspace(*FNN_RANGES["y"], 21).round(6))
    force: tuple[float, ...] = tuple(float(f) for f in range(1, 11))
    angle: tuple[float, ...] = tuple(np.linspace(*FNN_RANGES["angle"], 31).round(6))

    def frame(self, object_types: tuple[int, ...]) -> pd.DataFrame:
        """The grid as a DataFrame with :data:`FNN_FEATURES`, types outermost."""
        axes = np.meshgrid(self.x, self.y, self.force, self.angle, object_types, indexing="ij")
        columns = {name: axis.reshape(-1) for name, axis in zip(FNN_FEATURES, axes, strict=True)}
        frame = pd.DataFrame(columns)
        frame["object_type"] = frame["object_type"].astype(np.int8)
        return frame

    @classmethod
    def for_model(cls, model: Any) -> SettingsGrid:
        """The default grid's sizes over the range ``model`` was trained on (an
        :class:`~grasplens.learn.fnn.FNNClassifier`'s ``feature_low_`` .. ``feature_high_``):
        whole force levels when both ends are whole, else 10 forces. A model without a recorded
        range (a baseline pipeline) gets :data:`DEFAULT_GRID`, the paper's ranges."""
        low, high = getattr(model, "feature_low_", None), getattr(model, "feature_high_", None)
        if low is None or high is None:
            return DEFAULT_GRID
        (x0, y0, f0, a0), (x1, y1, f1, a1) = np.asarray(low, float), np.asarray(high, float)
        whole = float(f0).is_integer() and float(f1).is_integer() and f1 - f0 <= 100
        force = np.arange(f0, f1 + 1) if whole else np.linspace(f0, f1, 10)
        return cls(
            x=tuple(np.linspace(x0, x1, 15).round(6)),
            y=tuple(np.linspace(y0, y1, 21).round(6)),
            force=tuple(float(f) for f in force),
            angle=tuple(np.linspace(a0, a1, 31).round(6)),
        )


DEFAULT_GRID = SettingsGrid()


#: best_settings keeps the best setting of each of these combinations: one row per type and
#: force level, so the table says what each force level can reach on each object type.
DISTINCT_SETTINGS: tuple[str, ...] = ("object_type", "force")


#: Rows of the settings grid predicted at a time by :func:`best_settings`.
_CHUNK = 25_000


def best_settings(
    model: Any,
    object_type: int | str | None = None,
    n: int = 10,
    grid: SettingsGrid | None = None,
    *,
    distinct: tuple[str, ...] = DISTINCT_SETTINGS,
    progress: Callable[[int, int], None] | None = None,
) -> pd.DataFrame:
    """The ``n`` settings of ``grid`` with the highest predicted success, like the paper's Table 2.

    Parameters
    ----------
    model : a fitted model whose ``predict_proba`` takes a DataFrame with :data:`FNN_FEATURES`
        (the network or a study's baseline).
    object_type : a code 0..3 or a name; None ranks all four types together.
    n : how many rows.
    grid : the settings to rank; default :meth:`SettingsGrid.for_model`, the range the model
        was trained on (the paper's ranges for a sweep).
    distinct : columns of the grid; only the best setting of each combination of their values
        is listed (default: one per object type and force level). Neighbouring grid points
        predict alike, so without it (``distinct=()``) the top rows are often one corner of
        the grid seen at nearby settings.
    progress : called as ``progress(done, total)`` as the grid's rows are predicted (in chunks
        of :data:`_CHUNK` rows).

    Returns
    -------
    DataFrame of at most ``n`` rows, best first (ties keep the grid's order), columns ``x``,
    ``y``, ``probability``, ``angle``, ``force``, ``object_type`` (code), ``type_name``.
    """
    if not isinstance(n, (int, np.integer)) or n < 1:
        raise LearnError(f"n = {n!r}; expected an integer >= 1 (how many settings to list)")
    types = tuple(range(len(OBJECT_TYPES))) if object_type is None else (
        object_type_code(object_type),)  # fmt: skip
    unknown = sorted(set(distinct) - set(FNN_FEATURES))
    if unknown:
        raise LearnError(
            f"distinct = {distinct!r} names {unknown}; expected columns of {FNN_FEATURES}"
        )
    frame = (SettingsGrid.for_model(model) if grid is None else grid).frame(types)
    probability = np.empty(len(frame))
    for start in range(0, len(frame), _CHUNK):
        rows = frame.iloc[start : start + _CHUNK]
        probability[start : start + len(rows)] = model.predict_proba(rows)[:, 1]
        if progress is not None:
            progress(start + len(rows), len(frame))
    frame["probability"] = probability
    ranked = frame.sort_values("probability", ascending=False, kind="stable")
    if distinct:
        ranked = ranked.drop_duplicates(subset=list(distinct), keep="first")
    top = ranked.head(int(n))
    if (top["force"] % 1 == 0).all():  # force levels are whole numbers: show them so
        top = top.assign(force=top["force"].astype(np.int64))
    top = top.assign(
        type_name=np.asarray(OBJECT_TYPES, dtype=object)[top["object_type"]],
    )
    columns = ["x", "y", "probability", "angle", "force", "object_type", "type_name"]
    return top[columns].reset_index(drop=True)


@dataclass(frozen=True)
class FnnStudy:
    """The three models fitted on one split and their scores on its test rows.

    Attributes
    ----------
    models : dict name -> fitted model, keys :data:`STUDY_MODELS`: ``"fnn"`` (an
        :class:`~grasplens.learn.fnn.FNNClassifier`), ``"logistic"``, ``"gradient_boosting"``
        (scikit-learn pipelines). Each ``predict_proba`` takes a DataFrame with
        :data:`FNN_FEATURES` (e.g. a heat-map grid) and returns (n, 2), column 1 = success.
    scores : DataFrame, index = model names in :data:`STUDY_MODELS` order, columns
        ``accuracy`` (threshold 0.5), ``mse`` (Brier score, mean of (p - y)^2), ``auc``.
    calibration : dict name -> DataFrame with columns ``mean_predicted`` and
        ``fraction_positive`` (``sklearn.calibration.calibration_curve``, 10 uniform bins, empty
        bins left out).
    test : DataFrame, the test rows of the checked table (x, y, force, angle, object_type,
        success, type_name and the table's other columns) plus ``p_fnn``, ``p_logistic``,
        ``p_gradient_boosting``: each model's probability of success.
    history : {"train_loss": [epochs floats], "val_loss": [...]}, the network's mean BCE per
        epoch on the training rows and on the test rows (not used for fitting).
    best : DataFrame, :func:`best_settings` of the network over all four types, top 10.
    train_index, test_index : (n_train,), (n_test,) int, rows of the checked table in each part.
    seed, epochs, batch_size, test_size : the settings used.
    """

    models: dict[str, Any]
    scores: pd.DataFrame
    calibration: dict[str, pd.DataFrame]
    test: pd.DataFrame
    history: dict[str, list[float]]
    best: pd.DataFrame
    train_index: np.ndarray
    test_index: np.ndarray
    seed: int
    epochs: int
    batch_size: int
    test_size: float = 0.3
    paper: dict[str, float] = field(
        default_factory=lambda: {"accuracy": PAPER_ACCURACY, "mse": PAPER_MSE}
    )

    @property
    def fnn(self) -> FNNClassifier:
        """The fitted network."""
        return self.models["fnn"]

    def to_dict(self) -> dict[str, Any]:
        """The numbers (not the models or the rows) as JSON-ready types."""
        return {
            "settings": {
                "seed": self.seed,
                "epochs": self.epochs,
                "batch_size": self.batch_size,
                "test_size": self.test_size,
                "n_train": len(self.train_index),
                "n_test": len(self.test_index),
            },  # fmt: skip
            "scores": {
                name: {k: float(v) for k, v in row.items()}
                for name, row in self.scores.to_dict(orient="index").items()
            },
            "paper": dict(self.paper),
            "calibration": {
                name: {c: curve[c].tolist() for c in curve.columns}
                for name, curve in self.calibration.items()
            },
            "best": self.best.to_dict(orient="records"),
        }


def run_study(
    table: pd.DataFrame | str | Path,
    *,
    seed: int = 0,
    epochs: int = 1000,
    batch_size: int = 64,
    test_size: float = 0.3,
    progress: Callable[[int, int], None] | None = None,
) -> FnnStudy:
    """Fit the network and the two baselines on one stratified split of ``table`` and score them.

    Parameters
    ----------
    table : what :func:`~grasplens.learn.fnn_data.load_fnn_table` accepts (a DataFrame, a
        CSV/Parquet file or a sweep folder); it is checked here.
    seed : seed of the split, the network and gradient boosting.
    epochs, batch_size : the network's (see :class:`~grasplens.learn.fnn.FNNClassifier`).
    progress : ``progress(done, total)`` after each epoch of the network.

    Raises
    ------
    LearnError
        The table is invalid, or has too few successes or failures to split.
    """
    checked = load_fnn_table(table)
    train, test = split_fnn_table(checked, test_size=test_size, seed=seed)
    X_train, y_train = train[list(FNN_FEATURES)], train[FNN_LABEL].to_numpy()
    X_test, y_test = test[list(FNN_FEATURES)], test[FNN_LABEL].to_numpy()
    fnn = FNNClassifier(epochs=epochs, batch_size=batch_size, random_state=seed)
    fnn.fit(X_train, y_train, eval_set=(X_test, y_test), progress=progress)
    models: dict[str, Any] = {"fnn": fnn}
    for name, model in baseline_models(seed).items():
        models[name] = model.fit(X_train, y_train)
    rows, curves = {}, {}
    test_rows = test.copy()
    for name in STUDY_MODELS:
        p = models[name].predict_proba(X_test)[:, 1]
        test_rows[f"p_{name}"] = p
        rows[name] = {
            "accuracy": accuracy_score(y_test, p >= 0.5),
            "mse": brier_score_loss(y_test, p),
            "auc": roc_auc_score(y_test, p),
        }
        fraction, mean = calibration_curve(y_test, p, n_bins=CALIBRATION_BINS)
        curves[name] = pd.DataFrame({"mean_predicted": mean, "fraction_positive": fraction})
    return FnnStudy(
        models=models,
        scores=pd.DataFrame.from_dict(rows, orient="index")[["accuracy", "mse", "auc"]],
        calibration=curves,
        test=test_rows,
        history={k: list(v) for k, v in fnn.history_.items()},
        best=best_settings(fnn),
        train_index=train.index.to_numpy(),
        test_index=test.index.to_numpy(),
        seed=int(seed),
        epochs=int(epochs),
        batch_size=int(batch_size),
        test_size=float(test_size),
    )

"""Figures of seed 003's success predictor, drawn from plain arrays and frames (Figs. 1-6 and a
reliability diagram), and the partial-dependence grids the heat-maps and force curves show.

Every function takes numbers a caller already has (a loss history, test rows with a predicted
probability, a grid of mean probabilities) and returns a :class:`matplotlib.figure.Figure` on an
Agg canvas, made without pyplot. Frames use the sweep table's columns (``x``, ``y`` in the
paper's position units, ``force`` level 1..10, ``angle`` rad, ``object_type`` code 0..3).
:func:`partial_dependence` is the one computation here: it asks a fitted model for its mean
probability while one input walks a grid. Not for training or scoring the models (see
:mod:`grasplens.learn`) nor for laying out the report (see :mod:`grasplens.report.fnn`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any, Protocol

import numpy as np
import pandas as pd
from matplotlib.figure import Figure
from matplotlib.ticker import MultipleLocator
from numpy.typing import ArrayLike

from grasplens.errors import ReportError
from grasplens.figures import new_figure

__all__ = [
    "FEATURES",
    "HISTOGRAM_PANELS",
    "POSITION_LIMITS",
    "TYPE_LABELS",
    "ProbabilisticModel",
    "angle_heatmap_figure",
    "force_curve_figure",
    "partial_dependence",
    "probability_histograms_figure",
    "probability_scatter_figure",
    "reliability_figure",
    "success_probability",
    "training_curve_figure",
]

#: The model's inputs, in the sweep table's column names.
FEATURES: tuple[str, ...] = ("x", "y", "force", "angle", "object_type")

#: Object type code (index) -> the label a figure shows (seed 003 section 3.1).
TYPE_LABELS: tuple[str, ...] = (
    "handle, smooth (0)",
    "handle, rough (1)",
    "no handle, smooth (2)",
    "no handle, rough (3)",
)

#: The paper's sampling ranges of the grasp position: x in [-1.5, -0.8], y in [-1.5, -0.5].
POSITION_LIMITS: dict[str, tuple[float, float]] = {"x": (-1.5, -0.8), "y": (-1.5, -0.5)}

_CMAP = "viridis"
_TYPE_COLOURS = ("#1b9e77", "#d95f02", "#7570b3", "#e7298a")
_PROBABILITY_LABEL = "Predicted success probability"


class ProbabilisticModel(Protocol):
    """A fitted binary classifier with scikit-learn's ``predict_proba`` and ``classes_``."""

    classes_: Any

    def predict_proba(self, X: pd.DataFrame) -> Any: ...


def _check_columns(df: pd.DataFrame, required: Sequence[str], what: str) -> None:
    if not isinstance(df, pd.DataFrame):
        raise ReportError(
            f"{what} is a {type(df).__name__}; expected a pandas DataFrame with columns "
            f"{list(required)}"
        )
    missing = [c for c in required if c not in df.columns]
    if missing:
        raise ReportError(
            f"{what} lacks column(s) {missing}; it has {list(map(str, df.columns))}, "
            f"expected at least {list(required)} (the sweep table's names)"
        )


def _type_codes(values: ArrayLike, what: str) -> np.ndarray:
    codes = np.asarray(values)
    bad = sorted(set(np.unique(codes).tolist()) - set(range(len(TYPE_LABELS))))
    if bad:
        raise ReportError(
            f"{what} has object_type value(s) {bad[:5]}; expected codes 0..{len(TYPE_LABELS) - 1} "
            "(0 handle-smooth, 1 handle-rough, 2 no-handle-smooth, 3 no-handle-rough)"
        )
    return codes.astype(np.int64)


def _probabilities(values: ArrayLike, what: str) -> np.ndarray:
    p = np.asarray(values, dtype=np.float64)
    bad = ~np.isfinite(p) | (p < 0.0) | (p > 1.0)
    if bad.any():
        raise ReportError(
            f"{what} holds {int(bad.sum())} value(s) outside [0, 1] or not finite "
            f"(first {p[bad][0]!r}); expected predicted probabilities"
        )
    return p


def success_probability(model: ProbabilisticModel, X: pd.DataFrame) -> np.ndarray:
    """``(n,) float`` probability of success (the class ``True`` / ``1``) for the rows of ``X``."""
    classes = list(np.asarray(model.classes_).tolist())
    positive = next((i for i, c in enumerate(classes) if c in (True, 1)), None)
    if positive is None:
        raise ReportError(f"the model's classes_ {classes} hold no success class (True or 1)")
    return np.asarray(model.predict_proba(X), dtype=np.float64)[:, positive]


def partial_dependence(
    model: ProbabilisticModel,
    data: pd.DataFrame,
    feature: str,
    values: ArrayLike,
    *,
    max_rows: int = 300,
) -> pd.DataFrame:
    """Mean predicted success probability with ``feature`` set to each of ``values`` and
    ``object_type`` to each code, the other inputs taken from the rows of ``data``.

    data : (n, 5+) frame with :data:`FEATURES`; at most ``max_rows`` evenly spaced rows are used.
    values : (k,) grid of ``feature`` (e.g. angles in rad, force levels).
    Returns a (4, k) frame: index object_type code 0..3, columns the grid values.

    Raises
    ------
    ReportError
        ``data`` lacks an input column or is empty, or ``feature`` is not an input.
    """
    _check_columns(data, FEATURES, "the data for the partial dependence")
    if feature not in FEATURES or feature == "object_type":
        raise ReportError(
            f"feature {feature!r} cannot be varied; expected one of {list(FEATURES[:-1])}"
        )
    if data.empty:
        raise ReportError("the data for the partial dependence has no rows")
    grid = np.asarray(values)
    keep = np.unique(np.linspace(0, len(data) - 1, min(max_rows, len(data))).round().astype(int))
    base = data.iloc[keep][list(FEATURES)].reset_index(drop=True)
    n_types, n_values, n_rows = len(TYPE_LABELS), len(grid), len(base)
    X = base.iloc[np.tile(np.arange(n_rows), n_types * n_values)].reset_index(drop=True)
    X[feature] = np.repeat(np.tile(grid, n_types), n_rows).astype(base[feature].dtype)
    X["object_type"] = np.repeat(np.arange(n_types), n_values * n_rows).astype(
        base["object_type"].dtype
    )
    p = success_probability(model, X).reshape(n_types, n_values, n_rows).mean(axis=2)
    return pd.DataFrame(p, index=pd.Index(range(n_types), name="object_type"), columns=grid)


def training_curve_figure(history: Mapping[str, Sequence[float]]) -> Figure:
    """Seed 003 Fig. 1: training and validation BCE loss per epoch.

    history : ``"train_loss"`` and optionally ``"val_loss"``, (epochs,) float each, as in
        ``FNNClassifier.history_``.

    Raises
    ------
    ReportError
        ``train_loss`` is missing or empty, the two lists differ in length, or a loss is not
        finite.
    """
    if "train_loss" not in history or len(history["train_loss"]) == 0:
        raise ReportError(
            f"the history has no train_loss (keys {sorted(history)}); expected the fitted "
            "FNNClassifier's history_ with per-epoch 'train_loss' and 'val_loss'"
        )
    curves = {"Training": np.asarray(history["train_loss"], dtype=np.float64)}
    if len(history.get("val_loss", ())) > 0:
        curves["Validation"] = np.asarray(history["val_loss"], dtype=np.float64)
    lengths = {name: len(c) for name, c in curves.items()}
    if len(set(lengths.values())) > 1:
        raise ReportError(f"train_loss and val_loss differ in length {lengths}; expected equal")
    for name, curve in curves.items():
        if not np.isfinite(curve).all():
            raise ReportError(f"{name.lower()} loss holds non-finite values; training diverged")
    fig = new_figure(6.0, 3.8)
    ax = fig.add_subplot(1, 1, 1)
    epochs = np.arange(1, lengths["Training"] + 1)
    for (name, curve), colour in zip(curves.items(), ("#1f77b4", "#ff7f0e"), strict=False):
        ax.plot(epochs, curve, label=f"{name} (last {curve[-1]:.3f})", color=colour)
    ax.set_xlabel("Epoch")
    ax.set_ylabel("Binary cross-entropy loss")
    ax.set_xlim(1, max(int(epochs[-1]), 2))
    ax.set_title("FNN training curve (the paper's Fig. 1)", fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize="small")
    fig.tight_layout()
    return fig


def probability_scatter_figure(rows: pd.DataFrame, column: str = "probability") -> Figure:
    """Seed 003 Fig. 2: predicted probability over the grasp position, one panel per type.

    rows : (n, 4+) frame with ``x``, ``y`` (paper units), ``object_type`` and ``column``
        (probability in [0, 1]). The colour scale is fixed to [0, 1] so panels compare.

    Raises
    ------
    ReportError
        A column is missing, an object type is not 0..3 or a probability not in [0, 1].
    """
    _check_columns(rows, ("x", "y", "object_type", column), "the rows of the scatter plot")
    codes = _type_codes(rows["object_type"], "the rows of the scatter plot")
    p = _probabilities(rows[column], f"column {column!r}")
    x, y = rows["x"].to_numpy(dtype=float), rows["y"].to_numpy(dtype=float)
    fig = new_figure(9.0, 7.2)
    axes = fig.subplots(2, 2, sharex=True, sharey=True)
    images = []
    for code, ax in enumerate(axes.flat):
        mask = codes == code
        images.append(ax.scatter(x[mask], y[mask], c=p[mask], cmap=_CMAP, vmin=0, vmax=1, s=10))
        mean = f", mean {p[mask].mean():.2f}" if mask.any() else ""
        ax.set_title(f"{TYPE_LABELS[code]}: n = {int(mask.sum())}{mean}", fontsize=10)
        if not mask.any():
            ax.text(0.5, 0.5, "no rows", transform=ax.transAxes, ha="center", color="#777777")
        ax.set_xlim(*POSITION_LIMITS["x"])
        ax.set_ylim(*POSITION_LIMITS["y"])
        ax.xaxis.set_major_locator(MultipleLocator(0.2))  # 0.1 steps crowd neighbouring panels
    for ax in axes[1]:
        ax.set_xlabel("Position X (paper units)")
    for ax in axes[:, 0]:
        ax.set_ylabel("Position Y (paper units)")
    fig.suptitle("Predicted success probability by position (the paper's Fig. 2)", fontsize=11)
    fig.tight_layout(rect=(0.0, 0.0, 0.88, 1.0))
    cax = fig.add_axes((0.9, 0.12, 0.02, 0.76))
    fig.colorbar(images[0], cax=cax, label=_PROBABILITY_LABEL)  # one scale [0, 1] for all
    return fig


def _grid_values(grid: pd.DataFrame, what: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    if not isinstance(grid, pd.DataFrame) or grid.empty:
        raise ReportError(
            f"{what} is empty or not a DataFrame; expected partial_dependence(...)'s "
            "(object types x grid values) frame"
        )
    codes = _type_codes(grid.index, what)
    values = np.asarray(grid.columns, dtype=np.float64)
    return codes, values, _probabilities(grid.to_numpy(), what)


def angle_heatmap_figure(grid: pd.DataFrame) -> Figure:
    """Seed 003 Fig. 3: mean predicted probability over the grasp angle, one row per type.

    grid : (types, k) frame from :func:`partial_dependence` over ``angle`` (rad, increasing);
        the colour scale is fixed to [0, 1].
    """
    codes, angles, p = _grid_values(grid, "the angle grid")
    if len(angles) < 2 or np.any(np.diff(angles) <= 0):
        raise ReportError(f"the angle grid {angles.tolist()} must have >= 2 increasing angles")
    mids = (angles[1:] + angles[:-1]) / 2
    x_edges = np.concatenate([[angles[0] - (mids[0] - angles[0])], mids])
    x_edges = np.append(x_edges, angles[-1] + (angles[-1] - mids[-1]))
    fig = new_figure(8.0, 1.6 + 0.55 * len(codes))
    ax = fig.add_subplot(1, 1, 1)
    mesh = ax.pcolormesh(x_edges, np.arange(len(codes) + 1) - 0.5, p, cmap=_CMAP, vmin=0, vmax=1)
    ax.set_yticks(range(len(codes)), [TYPE_LABELS[c] for c in codes])
    ax.invert_yaxis()  # type 0 on top, as read
    ax.set_xlabel("Grasp angle (rad, 0 = horizontal)")
    ax.set_title("Mean predicted success over the grasp angle (the paper's Fig. 3)", fontsize=10)
    fig.colorbar(mesh, ax=ax, fraction=0.04, pad=0.02, label="Mean probability")
    fig.tight_layout()
    return fig


def force_curve_figure(grid: pd.DataFrame, observed: pd.DataFrame | None = None) -> Figure:
    """Seed 003 Fig. 4: mean predicted probability against the force level, one line per type.

    grid : (types, 10) frame from :func:`partial_dependence` over ``force`` (levels 1..10).
    observed : optional (types, levels) frame of the measured success rate, drawn as dots.
    """
    codes, forces, p = _grid_values(grid, "the force grid")
    fig = new_figure(6.4, 4.2)
    ax = fig.add_subplot(1, 1, 1)
    for row, code in enumerate(codes):
        colour = _TYPE_COLOURS[code]
        ax.plot(forces, p[row], marker="o", ms=4, color=colour, label=TYPE_LABELS[code])
        if observed is not None and code in observed.index:
            seen = observed.loc[code]
            ax.plot(
                np.asarray(seen.index, dtype=float), seen.to_numpy(dtype=float), linestyle="none",
                marker="x", ms=5, color=colour, alpha=0.6,
            )  # fmt: skip
    ax.set_xticks(forces)
    ax.set_ylim(-0.02, 1.02)  # measured rates of 0 and 1 stay visible
    ax.set_xlabel("Gripping force level (1-10)")
    ax.set_ylabel("Mean predicted success probability")
    title = "Success against force (the paper's Fig. 4)"
    ax.set_title(title + ("; x: measured rate" if observed is not None else ""), fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize="small", loc="lower right")  # success rises with force: that corner is free
    fig.tight_layout()
    return fig


#: Seed 003 Figs. 5 and 6: which types share a histogram panel.
HISTOGRAM_PANELS: tuple[tuple[str, tuple[int, int]], ...] = (
    ("With handle (the paper's Fig. 5)", (0, 1)),
    ("Without handle (the paper's Fig. 6)", (2, 3)),
)


def probability_histograms_figure(rows: pd.DataFrame, column: str = "probability") -> Figure:
    """Seed 003 Figs. 5-6: distributions of the predicted probability, smooth vs rough, one
    panel with handle and one without.

    rows : (n, 2+) frame with ``object_type`` and ``column`` (probability in [0, 1]).
    """
    _check_columns(rows, ("object_type", column), "the rows of the histograms")
    codes = _type_codes(rows["object_type"], "the rows of the histograms")
    p = _probabilities(rows[column], f"column {column!r}")
    bins = np.linspace(0.0, 1.0, 21)
    fig = new_figure(10.0, 3.8)
    axes = fig.subplots(1, 2, sharey=True)
    tallest = 1
    for ax, (title, pair) in zip(axes, HISTOGRAM_PANELS, strict=True):
        for code in pair:
            values = p[codes == code]
            mean = f", mean {values.mean():.2f}" if len(values) else ""
            # Outlines, not filled bars: two overlapping translucent fills mix into a third colour.
            counts, _, _ = ax.hist(
                values, bins=bins, histtype="step", linewidth=1.8, color=_TYPE_COLOURS[code],
                label=f"{TYPE_LABELS[code]}: n = {len(values)}{mean}",
            )  # fmt: skip
            tallest = max(tallest, int(np.max(counts, initial=0)))
        ax.set_title(title, fontsize=10)
        ax.set_xlim(0.0, 1.0)
        ax.set_xlabel(_PROBABILITY_LABEL)
        ax.legend(fontsize="small", loc="upper center")
    axes[0].set_ylim(0, 1.3 * tallest)  # room for the legends above the bars
    axes[0].set_ylabel("Test grasps")
    fig.tight_layout()
    return fig


def reliability_figure(curves: Mapping[str, tuple[ArrayLike, ArrayLike]]) -> Figure:
    """Reliability diagram: observed success rate against mean predicted probability per bin,
    one line per model, with the diagonal of perfect calibration.

    curves : model label -> (mean predicted probability (b,), observed fraction (b,)), as from
        :func:`sklearn.calibration.calibration_curve` (which returns them the other way round).
    """
    if not curves:
        raise ReportError("no reliability curves given; expected model name -> (mean_p, rate)")
    fig = new_figure(5.2, 5.0)
    ax = fig.add_subplot(1, 1, 1)
    ax.plot([0, 1], [0, 1], linestyle="--", color="#7f7f7f", label="Perfectly calibrated")
    for name, (mean_p, rate) in curves.items():
        mean_p = _probabilities(mean_p, f"the mean probabilities of {name!r}")
        rate = _probabilities(rate, f"the observed rates of {name!r}")
        if mean_p.shape != rate.shape:
            raise ReportError(
                f"reliability curve of {name!r}: {mean_p.shape} mean probabilities but "
                f"{rate.shape} observed rates; expected one of each per bin"
            )
        ax.plot(mean_p, rate, marker="o", ms=4, label=name)
    ax.set_xlim(0.0, 1.0)
    ax.set_ylim(0.0, 1.0)
    ax.set_aspect("equal")
    ax.set_xlabel("Mean predicted probability (per bin)")
    ax.set_ylabel("Observed success rate")
    ax.set_title("Reliability of the three models (test split)", fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize="small", loc="upper left")
    fig.tight_layout()
    return fig

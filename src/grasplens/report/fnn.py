"""Report section of seed 003's experiment: the FNN success predictor next to two baselines.

The section shows the three models' scores beside the paper's (89.2 % accuracy, 0.073 MSE of
the probabilities), the top-10 settings in the layout of the paper's Table 2, the pictures of
Figs. 1-6 and a reliability diagram, and a paragraph of the trends measured in the data (force,
angle, handle, surface), worded from the numbers, not written in advance. The figures come from
:mod:`grasplens.report.fnn_figures`; the models and scores from :mod:`grasplens.learn`. This
module only lays them out.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from grasplens.errors import ReportError
from grasplens.figures import figure_to_png, save_png
from grasplens.report.fnn_figures import (
    FEATURES,
    TYPE_LABELS,
    ProbabilisticModel,
    _check_columns,
    angle_heatmap_figure,
    force_curve_figure,
    partial_dependence,
    probability_histograms_figure,
    probability_scatter_figure,
    reliability_figure,
    training_curve_figure,
)
from grasplens.report.html import Section, escape, image_html, paragraph_html, table_html
from grasplens.report.papers import PAPERS

_PAPER = PAPERS["seed003"]

if TYPE_CHECKING:  # grasplens.learn is imported on use: it brings torch and skops
    from grasplens.learn.fnn_study import FnnStudy

__all__ = [
    "PAPER_SCORES",
    "SETTINGS_COLUMNS",
    "MODEL_LABELS",
    "FnnReportData",
    "fnn_report_sections",
    "fnn_sections",
    "report_data",
    "scores_table",
    "settings_table",
    "trend_sentences",
]

#: Seed 003 abstract and section 3: the FNN's accuracy and MSE of the probabilities on the test
#: split (no AUC is reported).
PAPER_SCORES: dict[str, float] = {"accuracy": 0.892, "mse": 0.073}

#: Seed 003 Table 2's column headings, from the sweep table's column names.
SETTINGS_COLUMNS: dict[str, str] = {
    "x": "Position X",
    "y": "Position Y",
    "probability": "Grasping Probability",
    "angle": "Angle",
    "force": "Force",
    "object_type": "Item Type",
}

_SCORE_COLUMNS = ("model", "accuracy", "mse", "auc")
_ANGLES = np.linspace(0.0, 3.0, 31)  # rad, the paper's range
_FORCES = np.arange(1, 11)  # the paper's levels
#: Two rates closer than this are reported as "about the same": below it a difference among a
#: few hundred test grasps is within sampling noise.
_SAME = 0.02


@dataclass(frozen=True)
class FnnReportData:
    """What the section shows, as plain values.

    history : per-epoch ``"train_loss"`` and ``"val_loss"`` of the FNN.
    scores : one row per model with columns ``model``, ``accuracy`` (fraction), ``mse`` (of the
        probabilities), ``auc``; the FNN's row is named ``fnn_name``.
    reliability : model label -> (mean predicted probability (b,), observed rate (b,)).
    test_rows : (n, 7+) test split with :data:`FEATURES`, ``success`` (bool) and ``probability``
        (the FNN's predicted success probability).
    model : the fitted FNN (``predict_proba`` on a frame of :data:`FEATURES`).
    best : the top settings, columns ``x, y, probability, angle, force, object_type``.
    fnn_name : the FNN's label in ``scores`` and ``reliability``.
    paper : the paper's ``accuracy`` and ``mse`` of the FNN.
    """

    history: Mapping[str, Sequence[float]]
    scores: pd.DataFrame
    reliability: Mapping[str, tuple[Any, Any]]
    test_rows: pd.DataFrame
    model: ProbabilisticModel
    best: pd.DataFrame
    fnn_name: str = "FNN"
    paper: Mapping[str, float] = field(default_factory=lambda: dict(PAPER_SCORES))


def scores_table(
    scores: pd.DataFrame, fnn_name: str = "FNN", paper: Mapping[str, float] = PAPER_SCORES
) -> pd.DataFrame:
    """The three models' accuracy, MSE and AUC and the paper's FNN row below them.

    scores : one row per model, columns ``model, accuracy, mse, auc``.

    Raises
    ------
    ReportError
        A column is missing.
    """
    _check_columns(scores, _SCORE_COLUMNS, "the score table")
    shown = scores[list(_SCORE_COLUMNS)].copy()
    shown["model"] = shown["model"].astype(str)
    row = {"model": f"{fnn_name} (the paper)", "auc": np.nan, **paper}
    shown = pd.concat([shown, pd.DataFrame([row])], ignore_index=True)
    shown["accuracy"] = [f"{a:.1%}" if np.isfinite(a) else "–" for a in shown["accuracy"]]
    return shown.rename(
        columns={"model": "Model", "accuracy": "Accuracy", "mse": "MSE", "auc": "AUC"}
    )


def settings_table(best: pd.DataFrame) -> pd.DataFrame:
    """The top settings in seed 003 Table 2's layout and headings; the type as its name.

    Raises
    ------
    ReportError
        A column of :data:`SETTINGS_COLUMNS` is missing.
    """
    _check_columns(best, tuple(SETTINGS_COLUMNS), "the best-settings table")
    shown = best[list(SETTINGS_COLUMNS)].reset_index(drop=True).copy()
    shown["force"] = shown["force"].astype(int)
    shown["object_type"] = [f"{TYPE_LABELS[int(c)]}" for c in shown["object_type"]]
    return shown.rename(columns=SETTINGS_COLUMNS)


def _trend(low: float, high: float, words: tuple[str, str, str]) -> str:
    """``words`` = (for high > low, for high < low, for about equal)."""
    if np.isnan(low) or np.isnan(high):
        return "cannot be compared (no grasps on one side)"
    if abs(high - low) < _SAME:
        return words[2]
    return words[0] if high > low else words[1]


_RISES = ("rises", "falls", "stays about the same")
_MORE = ("more often than", "less often than", "about as often as")


def _rate(rows: pd.DataFrame, mask: pd.Series) -> tuple[float, int]:
    n = int(mask.sum())
    return (float(rows.loc[mask, "success"].mean()) if n else float("nan")), n


def _are_levels(force: np.ndarray) -> bool:
    """The sweep's force: whole levels 1 to 10 (the paper's), not a user's forces in N."""
    return bool(force.size) and bool(
        np.all(force == np.round(force)) and force.min() >= 1 and force.max() <= 10
    )


def _force_halves(force: np.ndarray, middle: float) -> tuple[str, str]:
    """How the lower and upper half of the forces are named: ``"at force levels 1-5"`` and
    ``"at levels 6-10"`` for whole levels (a level 5.5 does not exist), else ``"at forces up
    to 22"`` and ``"above"``."""
    if not _are_levels(force):
        return f"at forces up to {middle:g}", "above"
    low, high = force[force <= middle], force[force > middle]

    def span(values: np.ndarray) -> str:
        a, b = int(values.min()), int(values.max())
        return f"{a}" if a == b else f"{a}-{b}"

    low_text = f"at force levels {span(low)}" if low.size else "at no force level"
    return low_text, (f"at levels {span(high)}" if high.size else "at no higher level")


def _level(value: float, force: np.ndarray) -> str:
    """A point of the FNN's force grid: ``"level 3"`` for whole levels, else the number."""
    return f"level {value:g}" if _are_levels(force) else f"{value:g}"


def trend_sentences(
    rows: pd.DataFrame, force_grid: pd.DataFrame, angle_grid: pd.DataFrame
) -> list[str]:
    """Sentences on the trends of seed 003's discussion, from the measured success rates of
    ``rows`` (columns :data:`FEATURES` and ``success``) and the FNN's mean probabilities
    (``force_grid`` over levels 1..10, ``angle_grid`` over rad, both from
    :func:`~grasplens.report.fnn_figures.partial_dependence`).
    """
    _check_columns(rows, (*FEATURES, "success"), "the rows for the trends")
    sentences = []
    # The lower and upper half of the forces, the lowest and highest third of the angles, as
    # the data spans them (levels 1-5 / 6-10 and < 1 / > 2 rad for a sweep; a user's own units
    # otherwise).
    force, angle = rows["force"].to_numpy(float), rows["angle"].to_numpy(float)
    f_mid = (force.min() + force.max()) / 2 if len(rows) else np.nan
    a_low, a_high = (
        (angle.min() + (angle.max() - angle.min()) * k / 3 for k in (1, 2))
        if len(rows) else (np.nan, np.nan)
    )  # fmt: skip
    weak, strong = _rate(rows, rows["force"] <= f_mid), _rate(rows, rows["force"] > f_mid)
    pd_force = force_grid.mean(axis=0)
    low_words, high_words = _force_halves(force, f_mid)
    sentences.append(
        f"Force: the measured success rate {_trend(weak[0], strong[0], _RISES)} "
        f"with force ({weak[0]:.2f} {low_words}, n = {weak[1]}; "
        f"{strong[0]:.2f} {high_words}, n = {strong[1]}); the FNN's mean probability goes "
        f"from {pd_force.iloc[0]:.2f} at force {_level(pd_force.index[0], force)} to "
        f"{pd_force.iloc[-1]:.2f} at {_level(pd_force.index[-1], force)}."
    )
    flat, steep = _rate(rows, rows["angle"] < a_low), _rate(rows, rows["angle"] > a_high)
    pd_angle = angle_grid.mean(axis=0)
    sentences.append(
        f"Angle: the measured rate {_trend(flat[0], steep[0], _RISES)} from nearly "
        f"horizontal to steep grasps ({flat[0]:.2f} below {a_low:.1f} rad, n = {flat[1]}; "
        f"{steep[0]:.2f} above {a_high:.1f} rad, n = {steep[1]}); the FNN predicts "
        f"{pd_angle.iloc[0]:.2f} at {pd_angle.index[0]:.1f} rad and {pd_angle.iloc[-1]:.2f} at "
        f"{pd_angle.index[-1]:.1f} rad."
    )
    handle, bare = _rate(rows, rows["object_type"] <= 1), _rate(rows, rows["object_type"] >= 2)
    verdict = _trend(bare[0], handle[0], _MORE)
    sentences.append(
        f"Handle: objects with a handle succeed {verdict} those without "
        f"({handle[0]:.2f}, n = {handle[1]}, against {bare[0]:.2f}, n = {bare[1]})"
        + (
            ", as the paper reports."
            if verdict == _MORE[0]
            else "; the paper finds handles easier."
        )
    )
    smooth = _rate(rows, rows["object_type"].isin((0, 2)))
    rough = _rate(rows, rows["object_type"].isin((1, 3)))
    sentences.append(
        f"Surface: rough objects succeed {_trend(smooth[0], rough[0], _MORE)} "
        f"smooth ones ({rough[0]:.2f}, n = {rough[1]}, against {smooth[0]:.2f}, "
        f"n = {smooth[1]}); the paper's histograms show smooth above rough."
    )
    return sentences


def _closing(scores: pd.DataFrame, fnn_name: str, paper: Mapping[str, float]) -> str:
    fnn = scores[scores["model"].astype(str) == fnn_name]
    if fnn.empty:
        return f"No {fnn_name!r} row in the scores; cannot compare with the paper."
    acc, mse = float(fnn["accuracy"].iloc[0]), float(fnn["mse"].iloc[0])
    return (
        f"On the test split the FNN reaches {acc:.1%} accuracy and an MSE of the probabilities "
        f"of {mse:.3f}; the paper reports {paper['accuracy']:.1%} and "
        f"{paper['mse']:.3f} on its own (unpublished) data, so the numbers compare "
        "only in kind."
    )


def _observed_by_force(rows: pd.DataFrame) -> pd.DataFrame:
    return rows.groupby(["object_type", "force"])["success"].mean().unstack("force")


def fnn_report_sections(
    data: FnnReportData, out_dir: str | os.PathLike[str] | None = None
) -> list[Section]:
    """The "Success predictor" section from plain values; PNGs are embedded in the HTML and,
    when ``out_dir`` is given, also written there (``fig1_training.png`` ...).

    Raises
    ------
    ReportError
        A frame lacks a column the section needs (the message names it), or ``out_dir``
        cannot be written.
    """
    rows = data.test_rows
    _check_columns(rows, (*FEATURES, "success", "probability"), "the test rows")
    folder = None if out_dir is None else Path(out_dir)
    if folder is not None:
        try:
            folder.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise ReportError(f"cannot create the figure folder {str(folder)!r}: {exc}") from exc

    def picture(make: Callable[[], Figure], name: str, alt: str, caption: str) -> str:
        fig = make()
        if folder is not None:
            save_png(fig, folder / name)
        return image_html(figure_to_png(fig), alt, caption)

    angle_grid = partial_dependence(data.model, rows, "angle", _ANGLES)
    force_grid = partial_dependence(data.model, rows, "force", _FORCES)
    n_test = len(rows)
    trends = trend_sentences(rows, force_grid, angle_grid)
    html = [
        paragraph_html(
            f"A feed-forward network (two hidden layers of 64 ReLU, sigmoid output, BCE loss, "
            f"Adam) predicts a grasp's success from its position (x, y), force level, angle and "
            f"object type, next to logistic regression and gradient boosting on the same 7:3 "
            f"split; {n_test} test grasps. MSE is the mean squared error of the predicted "
            "probabilities against the 0/1 outcomes (the paper's 0.073 metric)."
        ),
        table_html(
            scores_table(data.scores, data.fnn_name, data.paper),
            float_format="{:.3f}",
            caption="Scores on the test split, and the paper's",
        ),
        paragraph_html(_closing(data.scores, data.fnn_name, data.paper)),
        table_html(
            settings_table(data.best),
            float_format="{:.4f}",
            caption=f"Settings with the highest predicted success ({_PAPER.ref('Table 2')})",
        ),
        paragraph_html("Trends measured on the test grasps and in the FNN's predictions:"),
        "<ul>" + "".join(f"<li>{escape(s)}</li>" for s in trends) + "</ul>",
        picture(
            lambda: training_curve_figure(data.history), "fig1_training.png",
            "FNN training curve", "Fig. 1: training and validation loss per epoch",
        ),
        picture(
            lambda: probability_scatter_figure(rows), "fig2_scatter.png",
            "probability scatter by object type",
            "Fig. 2: the FNN's predicted probability of each test grasp over its position",
        ),
        picture(
            lambda: angle_heatmap_figure(angle_grid), "fig3_angle.png", "angle heat-map",
            "Fig. 3: mean predicted probability over the angle (other inputs from the test "
            "grasps)",
        ),
        picture(
            lambda: force_curve_figure(force_grid, _observed_by_force(rows)), "fig4_force.png",
            "force curves", "Fig. 4: mean predicted probability (lines) and measured success "
            "rate (x) per force level",
        ),
        picture(
            lambda: probability_histograms_figure(rows), "fig5_6_histograms.png",
            "probability distributions", "Figs. 5-6: distributions of the predicted "
            "probability of the test grasps, smooth against rough",
        ),
        picture(
            lambda: reliability_figure(data.reliability), "reliability.png",
            "reliability diagram", "Reliability: observed success rate against the predicted "
            "probability, per bin",
        ),
    ]  # fmt: skip
    return [Section(f"Success from operating parameters: {_PAPER.short}", "".join(html))]


def fnn_sections(study: FnnStudy, out_dir: str | os.PathLike[str] | None = None) -> list[Section]:
    """The seed 003 section of a :func:`grasplens.learn.fnn_study.run_study` result; PNGs are
    embedded and, when ``out_dir`` is given, also written there.

    Raises
    ------
    ReportError
        ``study`` is not an FnnStudy, a model's scores or test probabilities are missing, or
        ``out_dir`` cannot be written.
    """
    return fnn_report_sections(report_data(study), out_dir)


#: FnnStudy's model names -> the labels the section shows.
MODEL_LABELS: dict[str, str] = {
    "fnn": "FNN",
    "logistic": "Logistic regression",
    "gradient_boosting": "Gradient boosting",
}


def report_data(study: FnnStudy) -> FnnReportData:
    """The plain values of ``study`` that the section shows (the FNN's probability of each test
    row becomes column ``probability``)."""
    from grasplens.learn.fnn_study import FnnStudy

    if not isinstance(study, FnnStudy):
        raise ReportError(
            f"study is a {type(study).__name__}; expected the FnnStudy of "
            "grasplens.learn.fnn_study.run_study (or build an FnnReportData)"
        )
    names = list(study.scores.index)
    missing = [f"p_{n}" for n in names if f"p_{n}" not in study.test.columns]
    if "fnn" not in names or missing:
        raise ReportError(
            f"the study's scores list models {names} and its test rows lack {missing}; "
            "expected an 'fnn' row and a p_<model> column per model (run_study writes both)"
        )
    label = {n: MODEL_LABELS.get(str(n), str(n)) for n in names}
    scores = study.scores.rename(index=label).rename_axis("model").reset_index()
    reliability = {
        label[n]: (curve["mean_predicted"], curve["fraction_positive"])
        for n, curve in study.calibration.items()
        if n in label
    }
    return FnnReportData(
        history=study.history,
        scores=scores,
        reliability=reliability,
        test_rows=study.test.assign(probability=study.test["p_fnn"]),
        model=study.fnn,
        best=study.best,
        fnn_name=label["fnn"],
        paper=dict(study.paper),
    )

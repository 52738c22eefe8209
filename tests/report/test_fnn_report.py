"""Seed 003's pictures and report section, on a synthetic sweep whose trends are known.

The synthetic success probability rises with force, falls with angle and is higher with a
handle; a logistic regression fitted on it stands in for the FNN (any fitted predict_proba
model is what the figures need), so the partial-dependence grids and trend sentences have a
known direction.
"""

from __future__ import annotations

import dataclasses
import re

import numpy as np
import pandas as pd
import pytest
from numpy.testing import assert_allclose
from sklearn.linear_model import LogisticRegression

from grasplens.errors import ReportError
from grasplens.report import (
    FnnReportData,
    angle_heatmap_figure,
    fnn_report_sections,
    fnn_sections,
    force_curve_figure,
    partial_dependence,
    probability_histograms_figure,
    probability_scatter_figure,
    reliability_figure,
    report_data,
    scores_table,
    settings_table,
    training_curve_figure,
    trend_sentences,
)
from grasplens.report.fnn import MODEL_LABELS, PAPER_SCORES
from grasplens.report.fnn_figures import FEATURES, TYPE_LABELS

N = 600


def synthetic_table(n: int = N, seed: int = 0) -> pd.DataFrame:
    rng = np.random.default_rng(seed)
    table = pd.DataFrame(
        {
            "x": rng.uniform(-1.5, -0.8, n),
            "y": rng.uniform(-1.5, -0.5, n),
            "force": rng.integers(1, 11, n).astype(np.int64),
            "angle": rng.uniform(0.0, 3.0, n),
            "object_type": rng.integers(0, 4, n).astype(np.int8),
        }
    )
    logit = (
        0.5 * (table["force"] - 5)
        - 1.2 * (table["angle"] - 1.5)
        + 1.5 * (table["object_type"] <= 1)
        - 0.7
    )
    table["success"] = rng.random(n) < 1 / (1 + np.exp(-logit))
    return table


def synthetic_data(table: pd.DataFrame) -> FnnReportData:
    model = LogisticRegression().fit(table[list(FEATURES)], table["success"])
    rows = table.copy()
    rows["probability"] = model.predict_proba(table[list(FEATURES)])[:, 1]
    scores = pd.DataFrame(
        {
            "model": ["FNN", "logistic regression", "gradient boosting"],
            "accuracy": [0.8123, 0.8, 0.79],
            "mse": [0.1234, 0.13, 0.14],
            "auc": [0.9012, 0.89, 0.88],
        }
    )
    best = rows.nlargest(10, "probability")[
        ["x", "y", "probability", "angle", "force", "object_type"]
    ]
    bins = np.linspace(0.05, 0.95, 10)
    history = {"train_loss": np.linspace(0.7, 0.3, 50), "val_loss": np.linspace(0.7, 0.35, 50)}
    return FnnReportData(
        history={k: list(v) for k, v in history.items()},
        scores=scores,
        reliability={"FNN": (bins, bins), "logistic": (bins, np.clip(bins + 0.05, 0, 1))},
        test_rows=rows,
        model=model,
        best=best,
    )


@pytest.fixture(scope="module")
def data() -> FnnReportData:
    return synthetic_data(synthetic_table())


def test_training_curve_has_both_losses_per_epoch() -> None:
    fig = training_curve_figure({"train_loss": [0.7, 0.5, 0.4], "val_loss": [0.72, 0.6, 0.55]})
    (ax,) = fig.axes
    lines = ax.get_lines()
    assert [line.get_label().split(" ")[0] for line in lines] == ["Training", "Validation"]
    assert_allclose(lines[0].get_xdata(), [1, 2, 3])
    assert_allclose(lines[1].get_ydata(), [0.72, 0.6, 0.55])
    assert ax.get_xlabel() == "Epoch" and "cross-entropy" in ax.get_ylabel()


@pytest.mark.parametrize(
    ("history", "match"),
    [
        ({"val_loss": [0.5]}, "no train_loss"),
        ({"train_loss": [0.5, 0.4], "val_loss": [0.5]}, "differ in length"),
        ({"train_loss": [0.5, float("nan")]}, "non-finite"),
    ],
)
def test_training_curve_refuses_bad_history(history, match) -> None:
    with pytest.raises(ReportError, match=match):
        training_curve_figure(history)


def test_scatter_has_one_panel_per_type_with_its_rows(data: FnnReportData) -> None:
    rows = data.test_rows
    fig = probability_scatter_figure(rows)
    panels = fig.axes[:4]
    assert len(panels) == 4
    for code, ax in enumerate(panels):
        assert ax.get_title().startswith(TYPE_LABELS[code])
        points = np.asarray(ax.collections[0].get_offsets())
        mine = rows[rows["object_type"] == code]
        assert len(points) == len(mine)
        assert_allclose(np.sort(points[:, 0]), np.sort(mine["x"]))
        assert ax.get_xlim() == (-1.5, -0.8) and ax.get_ylim() == (-1.5, -0.5)
        assert ax.collections[0].get_clim() == (0.0, 1.0)
    assert fig.axes[-1].get_ylabel() == "Predicted success probability"  # the colour bar


def test_scatter_of_a_type_without_rows_says_so(data: FnnReportData) -> None:
    rows = data.test_rows[data.test_rows["object_type"] != 3]
    fig = probability_scatter_figure(rows)
    assert "n = 0" in fig.axes[3].get_title()
    assert [t.get_text() for t in fig.axes[3].texts] == ["no rows"]


@pytest.mark.parametrize(
    ("change", "match"),
    [
        (lambda r: r.drop(columns="y"), r"lacks column\(s\) \['y'\]"),
        (lambda r: r.assign(object_type=7), r"object_type value\(s\) \[7\]"),
        (lambda r: r.assign(probability=1.5), r"outside \[0, 1\]"),
    ],
)
def test_scatter_refuses_bad_rows(data: FnnReportData, change, match) -> None:
    with pytest.raises(ReportError, match=match):
        probability_scatter_figure(change(data.test_rows))


def test_scatter_refuses_a_non_frame() -> None:
    with pytest.raises(ReportError, match="expected a pandas DataFrame"):
        probability_scatter_figure(np.zeros((3, 4)))  # type: ignore[arg-type]


def test_partial_dependence_follows_the_known_trends(data: FnnReportData) -> None:
    angle = partial_dependence(data.model, data.test_rows, "angle", np.linspace(0, 3, 7))
    force = partial_dependence(data.model, data.test_rows, "force", np.arange(1, 11))
    assert angle.shape == (4, 7) and force.shape == (4, 10)
    assert list(angle.index) == [0, 1, 2, 3]
    assert (np.diff(angle.to_numpy(), axis=1) < 0).all()  # falls with angle
    assert (np.diff(force.to_numpy(), axis=1) > 0).all()  # rises with force
    assert (force.loc[0] > force.loc[2]).all()  # a handle helps


def test_partial_dependence_is_the_mean_over_the_rows(data: FnnReportData) -> None:
    rows = data.test_rows.iloc[:20]
    grid = partial_dependence(data.model, rows, "angle", [0.5], max_rows=20)
    X = rows[list(FEATURES)].assign(angle=0.5, object_type=np.int8(1))
    assert_allclose(grid.loc[1, 0.5], data.model.predict_proba(X)[:, 1].mean(), rtol=1e-12)


@pytest.mark.parametrize(
    ("feature", "frame", "match"),
    [
        ("object_type", None, "cannot be varied"),
        ("angle", "empty", "has no rows"),
        ("angle", "no force", r"lacks column\(s\) \['force'\]"),
    ],
)
def test_partial_dependence_refuses(data: FnnReportData, feature, frame, match) -> None:
    rows = {None: data.test_rows, "empty": data.test_rows.iloc[:0]}.get(frame)
    if frame == "no force":
        rows = data.test_rows.drop(columns="force")
    with pytest.raises(ReportError, match=match):
        partial_dependence(data.model, rows, feature, [0.0])


def test_angle_heatmap_axes_and_values(data: FnnReportData) -> None:
    grid = partial_dependence(data.model, data.test_rows, "angle", np.linspace(0, 3, 31))
    fig = angle_heatmap_figure(grid)
    ax = fig.axes[0]
    mesh = ax.collections[0]
    assert_allclose(np.asarray(mesh.get_array()).reshape(4, 31), grid.to_numpy())
    assert [t.get_text() for t in ax.get_yticklabels()] == list(TYPE_LABELS)
    assert ax.get_xlim() == pytest.approx((-0.05, 3.05))
    assert "angle" in ax.get_xlabel() and fig.axes[1].get_ylabel() == "Mean probability"


def test_angle_heatmap_refuses_unordered_angles() -> None:
    grid = pd.DataFrame([[0.5, 0.4]], index=[0], columns=[2.0, 1.0])
    with pytest.raises(ReportError, match="increasing"):
        angle_heatmap_figure(grid)


def test_force_curves_one_per_type_with_measured_rates(data: FnnReportData) -> None:
    grid = partial_dependence(data.model, data.test_rows, "force", np.arange(1, 11))
    observed = data.test_rows.groupby(["object_type", "force"])["success"].mean().unstack()
    ax = force_curve_figure(grid, observed).axes[0]
    curves = [line for line in ax.get_lines() if line.get_linestyle() == "-"]
    assert [line.get_label() for line in curves] == list(TYPE_LABELS)
    assert_allclose(curves[2].get_ydata(), grid.loc[2])
    assert_allclose(curves[0].get_xdata(), np.arange(1, 11))
    assert len(ax.get_lines()) == 8 and ax.get_ylim() == (-0.02, 1.02)


def test_force_curves_refuse_an_empty_grid() -> None:
    with pytest.raises(ReportError, match="empty"):
        force_curve_figure(pd.DataFrame())


def test_histograms_pair_smooth_and_rough(data: FnnReportData) -> None:
    fig = probability_histograms_figure(data.test_rows)
    assert len(fig.axes) == 2
    counts = data.test_rows["object_type"].value_counts()
    for ax, pair in zip(fig.axes, ((0, 1), (2, 3)), strict=True):
        labels = [t.get_text() for t in ax.get_legend().get_texts()]
        assert [lab.split(":")[0] for lab in labels] == [TYPE_LABELS[c] for c in pair]
        assert all(f"n = {counts[c]}" in lab for lab, c in zip(labels, pair, strict=True))
        for patch, code in zip(ax.patches, pair, strict=True):
            x, y = np.asarray(patch.get_xy()).T  # the step outline, closed on the baseline
            area = 0.5 * abs(np.dot(x, np.roll(y, 1)) - np.dot(y, np.roll(x, 1)))
            assert_allclose(area / 0.05, counts[code], rtol=1e-9)  # bins 0.05 wide
    assert "handle" in fig.axes[0].get_title() and "Without" in fig.axes[1].get_title()


def test_histograms_refuse_a_missing_column(data: FnnReportData) -> None:
    with pytest.raises(ReportError, match=r"lacks column\(s\) \['p_fnn'\]"):
        probability_histograms_figure(data.test_rows, column="p_fnn")


def test_reliability_has_the_diagonal_and_each_model() -> None:
    bins = np.array([0.1, 0.5, 0.9])
    ax = reliability_figure({"FNN": (bins, bins), "GB": (bins, [0.2, 0.5, 0.8])}).axes[0]
    labels = [line.get_label() for line in ax.get_lines()]
    assert labels == ["Perfectly calibrated", "FNN", "GB"]
    assert_allclose(ax.get_lines()[2].get_ydata(), [0.2, 0.5, 0.8])


@pytest.mark.parametrize(
    ("curves", "match"),
    [({}, "no reliability curves"), ({"FNN": ([0.1, 0.5], [0.2])}, "one of each per bin")],
)
def test_reliability_refuses(curves, match) -> None:
    with pytest.raises(ReportError, match=match):
        reliability_figure(curves)


def test_scores_table_puts_the_paper_below_the_models(data: FnnReportData) -> None:
    table = scores_table(data.scores)
    assert list(table.columns) == ["Model", "Accuracy", "MSE", "AUC"]
    assert table["Model"].iloc[-1] == "FNN (the paper)"
    assert table["Accuracy"].tolist() == ["81.2%", "80.0%", "79.0%", "89.2%"]
    assert table["MSE"].iloc[-1] == 0.073 and np.isnan(table["AUC"].iloc[-1])


def test_scores_table_refuses_a_missing_metric(data: FnnReportData) -> None:
    with pytest.raises(ReportError, match=r"score table lacks column\(s\) \['auc'\]"):
        scores_table(data.scores.drop(columns="auc"))


def test_settings_table_has_table_2_layout(data: FnnReportData) -> None:
    table = settings_table(data.best)
    assert list(table.columns) == [
        "Position X", "Position Y", "Grasping Probability", "Angle", "Force", "Item Type",
    ]  # fmt: skip
    assert len(table) == 10 and set(table["Item Type"]) <= set(TYPE_LABELS)


def test_trend_sentences_follow_the_data() -> None:
    table = synthetic_table(2000, seed=1)
    data = synthetic_data(table)
    force = partial_dependence(data.model, table, "force", np.arange(1, 11))
    angle = partial_dependence(data.model, table, "angle", np.linspace(0, 3, 4))
    text = " ".join(trend_sentences(table, force, angle))
    assert "success rate rises with force" in text
    assert "measured rate falls from nearly horizontal" in text
    assert "with a handle succeed more often than those without" in text
    assert "as the paper reports" in text
    # The opposite data gives the opposite words: nothing is written in advance.
    flipped = table.assign(success=~table["success"])
    text = " ".join(trend_sentences(flipped, force, angle))
    assert "rate falls with force" in text and "rate rises from nearly horizontal" in text
    assert "less often than those without" in text and "the paper finds handles easier" in text


def test_trend_sentences_split_the_data_where_it_lies() -> None:
    table = synthetic_table(400, seed=2)
    data = synthetic_data(table)
    force = partial_dependence(data.model, table, "force", np.arange(1, 11))
    angle = partial_dependence(data.model, table, "angle", np.linspace(0, 3, 4))
    sweep = " ".join(trend_sentences(table, force, angle))
    # Whole force levels 1-10: the halves are named by level (no "force 5.5" exists).
    assert "at force levels 1-5, n = " in sweep and "at levels 6-10, n = " in sweep
    assert "5.5" not in sweep and "at force level 1 to" in sweep
    assert "below 1.0 rad" in sweep
    # a table in newtons and over half the angles: the halves and thirds follow it
    own = table.assign(force=table["force"] * 4.0, angle=table["angle"] / 2)
    text = " ".join(trend_sentences(own, force, angle))
    weak = int((own["force"] <= 22).sum())
    assert f"at forces up to 22, n = {weak};" in text
    third = own["angle"].min() + (own["angle"].max() - own["angle"].min()) / 3
    assert f"below {third:.1f} rad" in text


def test_section_shows_the_tables_numbers_and_all_pictures(data: FnnReportData, tmp_path) -> None:
    (section,) = fnn_report_sections(data, out_dir=tmp_path / "figs")
    html = section.html
    assert html.count("data:image/png;base64,") == 6
    assert "<td>81.2%</td>" in html and "<td>0.123</td>" in html and "<td>0.901</td>" in html
    assert "<td>89.2%</td>" in html and "<td>0.073</td>" in html
    assert "81.2% accuracy and an MSE of the probabilities of 0.123" in html
    assert "Grasping Probability" in html and "Item Type" in html
    top = data.best["probability"].iloc[0]
    assert f"<td>{top:.4f}</td>" in html
    assert len(re.findall(r"<tr>", html.split("Table 2")[1].split("</table>")[0])) == 11
    assert sorted(p.name for p in (tmp_path / "figs").iterdir()) == [
        "fig1_training.png", "fig2_scatter.png", "fig3_angle.png", "fig4_force.png",
        "fig5_6_histograms.png", "reliability.png",
    ]  # fmt: skip


def test_section_refuses_test_rows_without_probabilities(data: FnnReportData) -> None:
    bad = FnnReportData(
        **{**data.__dict__, "test_rows": data.test_rows.drop(columns="probability")}
    )
    with pytest.raises(ReportError, match=r"test rows lacks column\(s\) \['probability'\]"):
        fnn_report_sections(bad)


# --- on a real study (grasplens.learn.fnn_study.run_study, a few epochs of the real network) ---


@pytest.fixture(scope="module")
def study(torch):
    from grasplens.learn.fnn_data import synthetic_fnn_table
    from grasplens.learn.fnn_study import run_study

    return run_study(synthetic_fnn_table(400, seed=0), seed=0, epochs=15)


def test_labels_and_paper_numbers_agree_with_learn() -> None:
    from grasplens.learn.fnn_data import OBJECT_TYPES
    from grasplens.learn.fnn_study import PAPER_ACCURACY, PAPER_MSE, STUDY_MODELS

    for label, name in zip(TYPE_LABELS, OBJECT_TYPES, strict=True):
        assert label.split(" (")[0].replace(", ", " ").replace(" ", "_") == name
    assert PAPER_SCORES == {"accuracy": PAPER_ACCURACY, "mse": PAPER_MSE}
    assert set(MODEL_LABELS) == set(STUDY_MODELS)


def test_study_section_shows_its_scores_and_all_pictures(study, tmp_path) -> None:
    (section,) = fnn_sections(study, out_dir=tmp_path)
    html = section.html
    assert html.count("data:image/png;base64,") == 6 and len(list(tmp_path.iterdir())) == 6
    for name, row in study.scores.iterrows():
        assert f"<td>{MODEL_LABELS[name]}</td><td>{row['accuracy']:.1%}</td>" in html
        assert f"<td>{row['mse']:.3f}</td><td>{row['auc']:.3f}</td>" in html
    assert "<td>FNN (the paper)</td><td>89.2%</td><td>0.073</td>" in html
    assert f"<td>{study.best['probability'].iloc[0]:.4f}</td>" in html


def test_report_data_takes_the_fnn_probability_and_reliability(study) -> None:
    data = report_data(study)
    assert_allclose(data.test_rows["probability"], study.test["p_fnn"])
    assert list(data.reliability) == ["FNN", "Logistic regression", "Gradient boosting"]
    assert data.history["train_loss"] == study.history["train_loss"]
    assert len(training_curve_figure(data.history).axes[0].get_lines()[0].get_xdata()) == 15


def test_report_data_refuses_what_is_not_a_study(study) -> None:
    with pytest.raises(ReportError, match="expected the FnnStudy"):
        fnn_sections(report_data(study))  # type: ignore[arg-type]


def test_report_data_refuses_a_study_without_a_models_probabilities(study) -> None:
    broken = dataclasses.replace(study, test=study.test.drop(columns="p_gradient_boosting"))
    with pytest.raises(ReportError, match=r"lack \['p_gradient_boosting'\]"):
        report_data(broken)

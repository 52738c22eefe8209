"""End-to-end explanations: feature, alternative, sentence, JSON, figure."""

from __future__ import annotations

import re

import numpy as np
import pandas as pd
import pytest
from matplotlib.image import AxesImage
from sklearn.tree import DecisionTreeClassifier

from grasplens.errors import ExplainError
from grasplens.explain import (
    Explanation,
    explain,
    explain_all_failures,
    explanation_figure,
    explanation_sentence,
    probability_text,
    values_sentence,
)
from grasplens.learn.threshold import MetricSumClassifier

FIG5 = (
    "The query grasp has a smaller regularity of the grasp polygon than the alternative; "
    "this implies the query grasp is likely to be unsuccessful compared to the alternative."
)
FIG4_COUNTERPART = (
    "The query grasp has a larger centroid-to-centre-of-mass distance score than the "
    "alternative; this implies the query grasp is predicted to successfully grasp the object "
    "compared to the alternative."
)


class SumAbove:
    """A fixed rule, so the expected answers can be worked out by hand: success iff sum >= 0.85."""

    classes_ = np.array([0, 1])

    def predict(self, X):
        return (np.asarray(X).sum(axis=1) >= 0.85).astype(int)

    def predict_proba(self, X):
        p = np.clip(np.asarray(X).sum(axis=1) / 2.0, 0.0, 1.0)
        return np.column_stack([1 - p, p])


# g0 fails (0.7); g1, g2, g3 succeed. q1 z-scores: g0 is 1.67 std below the mean, q2 at it.
TABLE = pd.DataFrame(
    {"q1": [0.2, 0.9, 0.7, 0.8], "q2": [0.5, 0.9, 0.5, 0.1]}, index=["g0", "g1", "g2", "g3"]
)


def test_predicted_failure_is_explained_by_regularity_against_the_closest_better_grasp():
    e = explain(SumAbove(), TABLE, None, "g0", ["q1", "q2"])
    # q1 gains: g1 0.7 - 0.4 = 0.3, g2 0.5 - 0 = 0.5, g3 0.6 - 0.4 = 0.2.
    assert (e.feature, e.alternative_id, e.prediction) == ("q1", "g2", 0)
    assert e.sentence == FIG5
    assert e.probability == pytest.approx(0.35)
    assert e.query_values == {"q1": 0.2, "q2": 0.5}
    assert e.alternative_values == {"q1": 0.7, "q2": 0.5}


def test_predicted_success_is_explained_against_a_worse_grasp():
    # g1: z(q1) = 0.93, z(q2) = 1.41 -> q2; the only predicted failure is g0.
    e = explain(SumAbove(), TABLE, None, "g1", ["q1", "q2"])
    assert (e.feature, e.alternative_id, e.prediction) == ("q2", "g0", 1)
    assert e.sentence == FIG4_COUNTERPART


def test_array_input_with_ids():
    e = explain(SumAbove(), TABLE.to_numpy(), [10, 11, 12, 13], 10, ["q1", "q2"])
    assert e.alternative_id == 12


def test_explain_all_failures_covers_every_predicted_failure():
    table = pd.concat([TABLE, pd.DataFrame({"q1": [0.1], "q2": [0.1]}, index=["g4"])])
    explanations = explain_all_failures(SumAbove(), table, None, ["q1", "q2"])
    assert [e.query_id for e in explanations] == ["g0", "g4"]
    assert all(e.prediction == 0 for e in explanations)


def test_with_a_fitted_metric_sum_model_the_alternative_has_the_opposite_prediction():
    rng = np.random.default_rng(0)
    df = pd.DataFrame(rng.random((30, 2)), columns=["q1", "q2"])
    model = MetricSumClassifier().fit(df, (df.sum(axis=1) > 1.0).astype(int))
    predicted = dict(zip(df.index, model.predict(df), strict=True))
    for e in explain_all_failures(model, df, None, ["q1", "q2"]):
        assert predicted[e.alternative_id] == 1
        assert e.alternative_values[e.feature] > e.query_values[e.feature]


def test_sentence_wording_for_both_predictions():
    assert explanation_sentence("q1", 0, 0.2, 0.7) == FIG5
    assert explanation_sentence("q1", 1, 0.9, 0.2).startswith(
        "The query grasp has a larger regularity of the grasp polygon than"
    )
    assert "the same area of the grasp polygon as" in explanation_sentence("q3", 1, 1, 1)
    assert "a smaller my_metric than" in explanation_sentence("my_metric", 0, 0, 1)


def test_sentences_name_the_metrics_plainly():
    """No "distance score metric": a metric's plain name, not name + "metric"."""
    for feature in ("q1", "q2", "q3"):
        for prediction, (q, a) in ((0, (0.2, 0.7)), (1, (0.7, 0.2))):
            sentence = explanation_sentence(feature, prediction, q, a)
            assert " metric " not in sentence
    assert "centroid-to-centre-of-mass distance score than" in explanation_sentence("q2", 0, 0, 1)


def test_values_sentence_has_the_numbers():
    text = values_sentence({"q1": 0.2}, {"q1": 0.7})
    assert text == "regularity of the grasp polygon (q1): query 0.2, alternative 0.7."


def test_json_round_trip():
    e = explain(SumAbove(), TABLE, None, "g0", ["q1", "q2"])
    assert Explanation.from_json(e.to_json()) == e


def test_bad_json_raises():
    with pytest.raises(ExplainError, match="not an explanation document"):
        Explanation.from_json('{"query_id": 1}')


def test_unknown_query_raises():
    with pytest.raises(ExplainError, match="query_id 'g9'"):
        explain(SumAbove(), TABLE, None, "g9", ["q1", "q2"])


def test_no_opposite_prediction_raises():
    with pytest.raises(ExplainError, match="no example is predicted failure"):
        explain(SumAbove(), TABLE.iloc[1:], None, "g1", ["q1", "q2"])


def test_duplicate_ids_raise():
    with pytest.raises(ExplainError, match="unique"):
        explain(SumAbove(), TABLE, ["a", "a", "b", "c"], "a", ["q1", "q2"])


def test_missing_column_raises():
    with pytest.raises(ExplainError, match=r"\['q3'\]"):
        explain(SumAbove(), TABLE, None, "g0", ["q1", "q3"])


def test_non_finite_values_raise():
    table = TABLE.copy()
    table.loc["g3", "q2"] = np.nan
    with pytest.raises(ExplainError, match=r"\['g3'\]"):
        explain(SumAbove(), table, None, "g0", ["q1", "q2"])


def test_non_binary_predictions_raise():
    class Three(SumAbove):
        def predict(self, X):
            return np.full(len(X), 2)

    with pytest.raises(ExplainError, match="0 \\(failure\\) or 1"):
        explain(Three(), TABLE, None, "g0", ["q1", "q2"])


@pytest.fixture(scope="module")
def failure_explanation():
    return explain(SumAbove(), TABLE, None, "g0", ["q1", "q2"])


def test_figure_has_two_image_panels_caption_and_values(failure_explanation):
    image = np.zeros((20, 30, 3), dtype=np.uint8)
    fig = explanation_figure(failure_explanation, query_image=image, alternative_image=image)
    assert len(fig.axes) == 2
    assert all(any(isinstance(a, AxesImage) for a in ax.get_children()) for ax in fig.axes)
    legend = [t.get_text() for t in fig.legends[0].get_texts()]
    assert legend == ["finger-object contact (one colour per finger)", "centre of mass"]
    captions = " ".join(t.get_text() for t in fig.texts).replace("\n", " ")
    assert captions == FIG5
    assert "0.200" in fig.axes[0].get_xlabel() and "0.700" in fig.axes[1].get_xlabel()
    assert "g0" in fig.axes[0].get_title() and "g2" in fig.axes[1].get_title()


def test_figure_falls_back_to_drawings(failure_explanation):
    drawing = {
        "contour": np.array([[0, 0], [4, 0], [4, 3], [0, 3]], dtype=float),
        "contacts": np.array([[1, 0], [4, 2], [0, 2]], dtype=float),
        "com": np.array([2.0, 1.5]),
    }
    fig = explanation_figure(
        failure_explanation, query_drawing=drawing, alternative_drawing=drawing
    )
    for ax in fig.axes:
        assert len(ax.patches) == 2  # contour and grasp polygon
        assert len(ax.collections) == 2  # contacts and centre of mass
    fig.canvas.draw()


def test_figure_rejects_a_bad_image(failure_explanation):
    with pytest.raises(ExplainError, match=r"\(H, W, 3\) uint8"):
        explanation_figure(failure_explanation, query_image=np.zeros((5, 5), dtype=np.uint8))


GOOD_DRAWING = {"contour": np.zeros((3, 2)), "contacts": np.zeros((3, 2)), "com": np.zeros(2)}


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"com": None}, "query_drawing has no 'com'; expected keys 'contour', 'contacts', 'com'"),
        (
            {"contour": np.zeros((3, 3))},
            "query_drawing['contour'] must be finite (k, 2); got (3, 3)",
        ),
        ({"com": np.zeros((1, 2))}, "query_drawing['com'] must be finite (2,); got (1, 2)"),
        (
            {"com": np.array([0.0, np.nan])},
            "query_drawing['com'] must be finite (2,); got (2,) with NaN or inf",
        ),
        ({"contacts": [[0, 0], [1]]}, "query_drawing['contacts'] must be numeric (k, 2): "),
    ],
    ids=["missing", "wide-contour", "2d-com", "nan-com", "ragged-contacts"],
)
def test_figure_rejects_a_bad_drawing_naming_the_key_and_shape(
    failure_explanation, change, message
):
    drawing = {k: v for k, v in {**GOOD_DRAWING, **change}.items() if v is not None}
    with pytest.raises(ExplainError, match=re.escape(message)):
        explanation_figure(failure_explanation, query_drawing=drawing)


def test_array_of_the_wrong_width_names_the_features_and_shape():
    with pytest.raises(
        ExplainError, match=re.escape("X must be (N, 2) for features ['q1', 'q2']; got (4, 1)")
    ):
        explain(SumAbove(), TABLE.to_numpy()[:, :1], None, 0, ["q1", "q2"])


@pytest.mark.parametrize(
    "X",
    [[["0.2", "low"], ["0.9", "0.9"]], TABLE.assign(q2=["a", "b", "c", "d"])],
    ids=["array", "frame"],
)
def test_text_metric_values_raise_explain_error_not_numpy_value_error(X):
    with pytest.raises(
        ExplainError, match=r"X must hold numbers for features \['q1', 'q2'\]: .*'(low|a)'"
    ):
        explain(SumAbove(), X, None, 0, ["q1", "q2"])


def test_ids_of_the_wrong_length_say_how_many_rows_there_are():
    with pytest.raises(ExplainError, match="2 ids for 4 rows of X"):
        explain(SumAbove(), TABLE, ["g0", "g1"], "g0", ["q1", "q2"])


def test_a_model_fitted_on_other_features_fails_with_the_inputs_named():
    tree = DecisionTreeClassifier(random_state=0).fit(np.eye(3), [0, 1, 1])
    with pytest.raises(
        ExplainError,
        match=re.escape("DecisionTreeClassifier.predict failed on X (4, 2) of ['q1', 'q2']: ")
        + ".*expecting 3 features",
    ):
        explain(tree, TABLE.to_numpy(), None, 0, ["q1", "q2"])


def _long_key_explanation(probability: float, prediction: int) -> Explanation:
    key = "a_rather_long_object_name/soft_hand/default/table:0/{}"
    return Explanation(
        query_id=key.format(17),
        alternative_id=key.format(123456),
        feature="q2",
        prediction=prediction,
        probability=probability,
        sentence=explanation_sentence("q2", prediction, 0.2, 0.9),
        query_values={"q1": 0.5, "q2": 0.2},
        alternative_values={"q1": 0.5, "q2": 0.9},
    )


def test_figure_text_stays_inside_and_says_what_the_marks_are():
    """Long grasp keys are wrapped inside the figure; the legend names the dots, the cross and
    the polygon; the caption sits right under the legend (no blank band) and can be left out."""
    drawing = {
        "contour": np.array([[0, 0], [4, 0], [4, 3], [0, 3]], dtype=float),
        "contacts": np.array([[1, 0], [4, 2], [0, 2]], dtype=float),
        "com": np.array([2.0, 1.5]),
    }
    exp = _long_key_explanation(0.3, 0)
    fig = explanation_figure(exp, query_drawing=drawing, alternative_drawing=drawing)
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    box = fig.bbox
    for ax in fig.axes:
        title = ax.title.get_window_extent(renderer)
        assert box.x0 <= title.x0 and title.x1 <= box.x1, ax.get_title()
        assert "123456" in ax.get_title() or "17" in ax.get_title()
    legend = fig.legends[0]
    assert [t.get_text() for t in legend.get_texts()] == [
        "finger-object contact",
        "centre of mass",
        "grasp polygon",
    ]
    (caption,) = fig.texts
    assert caption.get_text().replace("\n", " ") == exp.sentence
    gap = legend.get_window_extent(renderer).y0 - caption.get_window_extent(renderer).y1
    assert 0 <= gap < 0.05 * box.height  # the caption follows the legend
    plain = explanation_figure(exp, query_drawing=drawing, sentence=False)
    assert plain.texts == [] and plain.get_figheight() < fig.get_figheight()


@pytest.mark.parametrize(
    ("probability", "prediction", "text"),
    [
        (0.43, 0, "P(success) = 0.43 < 0.5"),
        (0.71, 1, "P(success) = 0.71 ≥ 0.5"),
        (0.4996, 0, "P(success) = 0.4996 < 0.5"),
        (0.5, 1, "P(success) = 0.50 ≥ 0.5"),
        (0.57, 0, "P(success) = 0.57 ≥ 0.5 (this model's label is not P ≥ 0.5)"),
    ],
)
def test_probability_text_stays_on_its_side_of_one_half(probability, prediction, text):
    assert probability_text(probability, prediction) == text


def test_metric_sum_explanation_shows_a_probability_that_agrees_with_its_label():
    """Seen in the report: "predicted failure, P(success) = 0.57"; the query's title now
    gives a probability on the label's side of 0.5."""
    rng = np.random.default_rng(1)
    table = pd.DataFrame(rng.random((60, 2)), columns=["q1", "q2"])
    y = (table.sum(axis=1) + 0.4 * rng.standard_normal(60) > 1.3).astype(int)
    model = MetricSumClassifier().fit(table, y)
    for query in table.index[model.predict(table) == 0][:5]:
        exp = explain(model, table, None, query, ["q1", "q2"])
        assert exp.probability < 0.5
        title = explanation_figure(exp).axes[0].get_title()
        assert "predicted failure" in title and "< 0.5" in title

"""The sentences of seed 000's explanations (Figs. 4-5) and the names of the metrics in them.

Not for choosing what to explain (see :mod:`grasplens.explain.explanation`).
"""

from __future__ import annotations

from collections.abc import Mapping

__all__ = [
    "FEATURE_PHRASES",
    "OUTCOME_PHRASES",
    "explanation_sentence",
    "feature_phrase",
    "values_sentence",
]

#: Feature column → phrase used in sentences; unknown columns use their own name.
FEATURE_PHRASES: dict[str, str] = {
    "q1": "regularity of the grasp polygon",
    "q2": "centroid-to-centre-of-mass distance score",
    "q3": "area of the grasp polygon",
}

#: Prediction (1 success, 0 failure) → what it implies, as seed 000's Figs. 4 and 5 word it.
OUTCOME_PHRASES: dict[int, str] = {
    1: "is predicted to successfully grasp the object compared to the alternative",
    0: "is likely to be unsuccessful compared to the alternative",
}


def feature_phrase(feature: str) -> str:
    """Human-readable name of ``feature`` (the column name when it is not in the table)."""
    return FEATURE_PHRASES.get(feature, feature)


def _comparison(query_value: float, alternative_value: float) -> str:
    # Words follow the numbers, so a lower-is-better feature still reads truthfully.
    if query_value < alternative_value:
        return "a smaller {phrase} than"
    if query_value > alternative_value:
        return "a larger {phrase} than"
    return "the same {phrase} as"


def explanation_sentence(
    feature: str, prediction: int, query_value: float, alternative_value: float
) -> str:
    """The caption of an explanation.

    For a predicted failure with a smaller regularity (seed 000, Fig. 5): "The query grasp has
    a smaller regularity of the grasp polygon than the alternative; this implies the query
    grasp is likely to be unsuccessful compared to the alternative." The phrases are the
    metrics' plain names (:data:`FEATURE_PHRASES`), without the paper's trailing "metric",
    which made "distance score metric" read as jargon.
    """
    comparison = _comparison(query_value, alternative_value).format(phrase=feature_phrase(feature))
    return (
        f"The query grasp has {comparison} the alternative; this implies the query grasp "
        f"{OUTCOME_PHRASES[int(prediction)]}."
    )


def values_sentence(
    query_values: Mapping[str, float], alternative_values: Mapping[str, float], digits: int = 3
) -> str:
    """The numbers behind an explanation, e.g. ``"regularity of the grasp polygon (q1):
    query 0.412, alternative 0.873; ..."``."""
    parts = [
        f"{feature_phrase(f)} ({f}): query {query_values[f]:.{digits}g}, "
        f"alternative {alternative_values[f]:.{digits}g}"
        for f in query_values
    ]
    return "; ".join(parts) + "."

"""Contrastive explanations of grasp-success predictions (seed 000, Figs. 2, 4, 5).

:mod:`~grasplens.explain.salience`: the most salient metric; :mod:`~grasplens.explain.alternatives`:
the contrasting grasp (Eq. 5, closest alternative); :mod:`~grasplens.explain.templates`: the
sentences; :mod:`~grasplens.explain.explanation`: the :class:`Explanation` value and
:func:`explain`; :mod:`~grasplens.explain.images`: the side-by-side figure.
"""

from grasplens.errors import ExplainError
from grasplens.explain.alternatives import alternative_scores, select_alternative
from grasplens.explain.explanation import Explanation, explain, explain_all_failures
from grasplens.explain.images import GraspDrawing, explanation_figure, probability_text
from grasplens.explain.salience import (
    HIGHER_IS_BETTER,
    higher_is_better,
    most_salient_feature,
    standardised_deviation,
)
from grasplens.explain.templates import (
    FEATURE_PHRASES,
    OUTCOME_PHRASES,
    explanation_sentence,
    feature_phrase,
    values_sentence,
)

__all__ = [
    "FEATURE_PHRASES",
    "HIGHER_IS_BETTER",
    "OUTCOME_PHRASES",
    "ExplainError",
    "Explanation",
    "GraspDrawing",
    "alternative_scores",
    "explain",
    "explain_all_failures",
    "explanation_figure",
    "explanation_sentence",
    "feature_phrase",
    "higher_is_better",
    "most_salient_feature",
    "probability_text",
    "select_alternative",
    "standardised_deviation",
    "values_sentence",
]

"""Contrastive explanations of grasp-success predictions (seed 000, Figs. 2, 4, 5).

:mod:`~grasplens.explain.salience`: the most salient metric; :mod:`~grasplens.explain.alternatives`:
the contrasting grasp (Eq. 5, closest alternative); :mod:`~grasplens.explain.templates`: the
sentences; :mod:`~grasplens.explain.explanation`: the :class:`Explanation` value and
:func:`explain`; :mod:`~grasplens.explain.images`: the side-by-side figure.

Every name is imported from its module on first use (``_EXPORTS``; see
:mod:`grasplens`), so importing the package loads none of them.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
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

#: Where each lazily imported name of ``__all__`` is defined.
_EXPORTS: dict[str, str] = {
    "FEATURE_PHRASES": "grasplens.explain.templates",
    "HIGHER_IS_BETTER": "grasplens.explain.salience",
    "OUTCOME_PHRASES": "grasplens.explain.templates",
    "ExplainError": "grasplens.errors",
    "Explanation": "grasplens.explain.explanation",
    "GraspDrawing": "grasplens.explain.images",
    "alternative_scores": "grasplens.explain.alternatives",
    "explain": "grasplens.explain.explanation",
    "explain_all_failures": "grasplens.explain.explanation",
    "explanation_figure": "grasplens.explain.images",
    "explanation_sentence": "grasplens.explain.templates",
    "feature_phrase": "grasplens.explain.templates",
    "higher_is_better": "grasplens.explain.salience",
    "most_salient_feature": "grasplens.explain.salience",
    "probability_text": "grasplens.explain.images",
    "select_alternative": "grasplens.explain.alternatives",
    "standardised_deviation": "grasplens.explain.salience",
    "values_sentence": "grasplens.explain.templates",
}

if not TYPE_CHECKING:  # type checkers see the imports above, not a catch-all __getattr__

    def __getattr__(name: str) -> object:
        from grasplens import _lazy_attribute

        return _lazy_attribute(__name__, _EXPORTS, name)

    def __dir__() -> list[str]:
        return sorted({*globals(), *__all__})

"""Contrastive explanations of a fitted classifier's grasp predictions (seed 000, Fig. 2).

For a query grasp: predict it, find its most salient metric
(:func:`~grasplens.explain.salience.most_salient_feature`, against the whole explained set),
pick the alternative grasp with the opposite prediction that shows that metric best
(:func:`~grasplens.explain.alternatives.select_alternative`, on the raw metric values, as seed
000 did with metrics in [0, 1]) and word it (:mod:`grasplens.explain.templates`). Not for
drawing (see :mod:`grasplens.explain.images`).
"""

from __future__ import annotations

import json
from collections.abc import Hashable, Sequence
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
import pandas as pd

from grasplens.errors import ExplainError
from grasplens.explain.alternatives import select_alternative
from grasplens.explain.salience import higher_is_better, most_salient_feature
from grasplens.explain.templates import explanation_sentence

__all__ = ["Explanation", "explain", "explain_all_failures"]


@dataclass(frozen=True)
class Explanation:
    """Why a grasp is predicted to succeed or fail, by contrast with an alternative grasp.

    Attributes
    ----------
    query_id, alternative_id : hashable (JSON: str or int)
        Identifiers of the two grasps, as given to :func:`explain`.
    feature : str
        The explained metric column.
    prediction : {0, 1}
        The query's predicted class (1 success); the alternative's is ``1 - prediction``.
    probability : float or None
        The model's probability of **success** for the query (None without ``predict_proba``).
    sentence : str
    query_values, alternative_values : dict str → float
        Every metric of each grasp, in feature order.
    """

    query_id: Any
    alternative_id: Any
    feature: str
    prediction: int
    probability: float | None
    sentence: str
    query_values: dict[str, float]
    alternative_values: dict[str, float]

    @property
    def alternative_prediction(self) -> int:
        return 1 - self.prediction

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    def to_json(self, indent: int | None = 2) -> str:
        return json.dumps(self.to_dict(), indent=indent)

    @classmethod
    def from_json(cls, text: str) -> Explanation:
        """Inverse of :meth:`to_json` (ids come back as JSON gives them: str, int or float)."""
        try:
            return cls(**json.loads(text))
        except (json.JSONDecodeError, TypeError) as exc:
            raise ExplainError(f"not an explanation document: {exc}") from exc


def _as_python(value: Any) -> Any:
    return value.item() if isinstance(value, np.generic) else value


def _prepare(
    model: Any, X: Any, ids: Sequence[Hashable] | None, features: Sequence[str]
) -> tuple[list[str], np.ndarray, list[Hashable], np.ndarray, np.ndarray | None]:
    """(features, values (N, k) float, ids (N,), predictions (N,) int 0/1, P(success) (N,) or
    None) of checked inputs."""
    features = [str(f) for f in features]
    default_ids = None
    if isinstance(X, pd.DataFrame):
        missing = [f for f in features if f not in X.columns]
        if missing:
            raise ExplainError(f"feature columns {missing} not in X; it has {list(X.columns)}")
        X, default_ids = X[features], list(X.index)
    try:
        values = np.asarray(X, dtype=float)
    except (TypeError, ValueError) as exc:  # text or ragged rows: numpy's error leaks otherwise
        raise ExplainError(f"X must hold numbers for features {features}: {exc}") from exc
    if values.ndim != 2 or values.shape[1] != len(features):
        raise ExplainError(
            f"X must be (N, {len(features)}) for features {features}; got {values.shape}"
        )
    if ids is None:
        ids = list(range(values.shape[0])) if default_ids is None else default_ids
    else:
        ids = list(ids)
    if len(ids) != values.shape[0]:
        raise ExplainError(f"{len(ids)} ids for {values.shape[0]} rows of X")
    if len(set(ids)) != len(ids):
        raise ExplainError("ids must be unique; found duplicates")
    if not np.isfinite(values).all():
        bad = [ids[i] for i in np.flatnonzero(~np.isfinite(values).all(axis=1))[:5]]
        raise ExplainError(f"metric values must be finite; rows {bad} are not")
    # Models fitted on a DataFrame expect its column names; those fitted on arrays do not.
    if getattr(model, "feature_names_in_", None) is not None:
        model_input = pd.DataFrame(values, columns=features)
    else:
        model_input = values
    try:
        predictions = np.asarray(model.predict(model_input))
    except Exception as exc:  # a model's own error, wrapped with what was given to it
        raise ExplainError(
            f"{type(model).__name__}.predict failed on X {values.shape} of {features}: {exc}"
        ) from exc
    if not np.isin(predictions, [0, 1]).all():
        raise ExplainError(
            f"model predictions must be 0 (failure) or 1 (success); got "
            f"{sorted(set(predictions.tolist()))[:5]}"
        )
    predictions = predictions.astype(int)
    probability = None
    if hasattr(model, "predict_proba"):
        classes = [int(c) for c in model.classes_]
        probability = np.asarray(model.predict_proba(model_input))[:, classes.index(1)]
    return features, values, ids, predictions, probability


def _explain_row(
    q: int,
    features: Sequence[str],
    values: np.ndarray,
    ids: Sequence[Hashable],
    predictions: np.ndarray,
    probability: np.ndarray | None,
) -> Explanation:
    prediction = int(predictions[q])
    j = most_salient_feature(values[q], values, prediction, features)
    i = select_alternative(
        values[q],
        values,
        predictions,
        prediction,
        j,
        higher_is_better=higher_is_better(features[j]),
    )
    feature = features[j]
    return Explanation(
        query_id=_as_python(ids[q]),
        alternative_id=_as_python(ids[i]),
        feature=feature,
        prediction=prediction,
        probability=None if probability is None else float(probability[q]),
        sentence=explanation_sentence(feature, prediction, values[q, j], values[i, j]),
        query_values={f: float(v) for f, v in zip(features, values[q], strict=True)},
        alternative_values={f: float(v) for f, v in zip(features, values[i], strict=True)},
    )


def explain(
    model: Any,
    X: Any,
    ids: Sequence[Hashable] | None,
    query_id: Hashable,
    features: Sequence[str],
) -> Explanation:
    """Explain the prediction of grasp ``query_id`` by a contrasting grasp from ``X``.

    Parameters
    ----------
    model : fitted classifier
        ``predict`` returns 1 (success) or 0 (failure); ``predict_proba`` is optional.
    X : DataFrame or (N, n) float
        Metric values of every grasp (queries and candidate alternatives). With a DataFrame
        the ``features`` columns are used.
    ids : sequence of N hashables or None
        Grasp identifiers, one per row; None uses the DataFrame index (or 0..N-1).
    query_id : hashable
        The grasp to explain; one of ``ids``.
    features : sequence of n str
        Metric names, in the order the model expects.

    Raises
    ------
    ExplainError
        ``query_id`` is unknown, the inputs disagree in shape or are not finite, the model's
        predictions are not 0/1, or no grasp has the opposite prediction.
    """
    features, values, ids, predictions, probability = _prepare(model, X, ids, features)
    try:
        q = ids.index(query_id)
    except ValueError:
        raise ExplainError(f"query_id {query_id!r} is not one of the {len(ids)} ids") from None
    return _explain_row(q, features, values, ids, predictions, probability)


def explain_all_failures(
    model: Any,
    X: Any,
    ids: Sequence[Hashable] | None,
    features: Sequence[str],
) -> list[Explanation]:
    """One :class:`Explanation` per grasp predicted to fail, in row order (see :func:`explain`).

    Returns an empty list when nothing is predicted to fail.

    Raises
    ------
    ExplainError
        As :func:`explain`; in particular when grasps are predicted to fail but none to succeed.
    """
    features, values, ids, predictions, probability = _prepare(model, X, ids, features)
    return [
        _explain_row(q, features, values, ids, predictions, probability)
        for q in np.flatnonzero(predictions == 0).tolist()
    ]

"""The contrastive alternative of a query grasp: seed 000, Eq. 5 as DESIGN.md corrects it.

Among the examples whose prediction is the opposite of the query's,

    i* = argmax_i  s · (x_ij − x_qj) − ‖x_i,−j − x_q,−j‖ / √(n − 1),

with ``s = +1`` when the query is predicted to fail (show a grasp better in feature j) and
``s = −1`` when it is predicted to succeed (show one worse in j). The distance over the other
features is *subtracted*: seed 000's text asks for the closest alternative, its printed Eq. 5
adds it. Not for choosing ``j`` (see :mod:`grasplens.explain.salience`).
"""

from __future__ import annotations

import numpy as np

from grasplens.errors import ExplainError

__all__ = ["alternative_scores", "select_alternative"]


def alternative_scores(
    x_query: np.ndarray,
    X: np.ndarray,
    query_prediction: int,
    j: int,
    *,
    higher_is_better: bool = True,
) -> np.ndarray:
    """``(N,) float`` Eq.-5 objective of every row of ``X`` (before the prediction filter).

    ``higher_is_better=False`` flips ``s`` for a feature where lower values are better, so the
    alternative of a predicted failure is still the *better* grasp. With one feature (n = 1)
    the distance term is 0.
    """
    x_query = np.asarray(x_query, dtype=float)
    X = np.asarray(X, dtype=float)
    n = x_query.size
    s = 1.0 if query_prediction == 0 else -1.0
    if not higher_is_better:
        s = -s
    gain = s * (X[:, j] - x_query[j])
    if n == 1:
        return gain
    others = np.delete(X - x_query, j, axis=1)
    return gain - np.linalg.norm(others, axis=1) / np.sqrt(n - 1)


def select_alternative(
    x_query: np.ndarray,
    X: np.ndarray,
    predictions: np.ndarray,
    query_prediction: int,
    j: int,
    *,
    higher_is_better: bool = True,
) -> int:
    """Row index ``i*`` in ``X`` of the alternative that shows feature ``j`` best.

    Parameters
    ----------
    x_query : (n,) float
        The query's metric values, on the same scale as ``X``.
    X : (N, n) float
        Candidate grasps' metric values.
    predictions : (N,) {0, 1}
        Predicted class of each row of ``X``; only rows with ``!= query_prediction`` compete.
    query_prediction : {0, 1}
        1 = the query is predicted to succeed, 0 = to fail.
    j : int
        Index of the explained feature.

    Ties go to the lowest row index.

    Raises
    ------
    ExplainError
        Shapes disagree, values are not finite, ``j`` is out of range, or no row has the
        opposite prediction.
    """
    x_query = np.asarray(x_query, dtype=float)
    X = np.asarray(X, dtype=float)
    predictions = np.asarray(predictions)
    if X.ndim != 2 or x_query.shape != (X.shape[1],) or predictions.shape != (X.shape[0],):
        raise ExplainError(
            f"expected x_query (n,), X (N, n), predictions (N,); got {x_query.shape}, "
            f"{X.shape}, {predictions.shape}"
        )
    if query_prediction not in (0, 1):
        raise ExplainError(
            f"query_prediction must be 0 (failure) or 1 (success); got {query_prediction!r}"
        )
    if not 0 <= j < x_query.size:
        raise ExplainError(f"feature index j={j} out of range for {x_query.size} features")
    if not (np.isfinite(x_query).all() and np.isfinite(X).all()):
        raise ExplainError("x_query and X must be finite; drop or impute missing metrics")
    opposite = predictions != query_prediction
    if not opposite.any():
        wanted = "success" if query_prediction == 0 else "failure"
        raise ExplainError(
            f"no example is predicted {wanted} (the opposite of the query) among {X.shape[0]}; "
            "a contrastive explanation needs at least one"
        )
    scores = alternative_scores(x_query, X, query_prediction, j, higher_is_better=higher_is_better)
    scores = np.where(opposite, scores, -np.inf)
    return int(np.argmax(scores))

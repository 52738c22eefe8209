"""Which metric best explains a grasp's prediction: the most salient feature (seed 000, Fig. 2).

Each metric of the query is standardised by the reference set's mean and standard deviation;
the salient one deviates furthest in the direction of the prediction: for a predicted success
the metric furthest *above* the mean, for a predicted failure the one furthest *below*. Higher
is better for q1 (regularity) and q2 (centroid-to-centre-of-mass score, 1 = same point); for q3
(area) seed 000 follows the theory that a larger polygon holds better, though it found the area
not predictive for its soft hand. Not for choosing the alternative grasp (see
:mod:`grasplens.explain.alternatives`).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from grasplens.errors import ExplainError

__all__ = ["HIGHER_IS_BETTER", "higher_is_better", "most_salient_feature", "standardised_deviation"]

#: Feature name → True when a higher value means a better grasp. Unknown names count as True.
HIGHER_IS_BETTER: dict[str, bool] = {"q1": True, "q2": True, "q3": True}


def higher_is_better(feature: str) -> bool:
    """Whether a higher value of ``feature`` means a better grasp (True for unknown names)."""
    return HIGHER_IS_BETTER.get(feature, True)


def standardised_deviation(x_query: np.ndarray, X_ref: np.ndarray) -> np.ndarray:
    """``(n,) float`` z-scores of ``x_query (n,)`` against ``X_ref (N, n)``.

    Population standard deviation (ddof 0); a feature constant over ``X_ref`` gets 0, since it
    cannot tell grasps apart.
    """
    x_query = np.asarray(x_query, dtype=float)
    X_ref = np.asarray(X_ref, dtype=float)
    if X_ref.ndim != 2 or x_query.shape != (X_ref.shape[1],) or X_ref.shape[0] == 0:
        raise ExplainError(
            f"x_query must be (n,) and X_ref (N, n) with N >= 1; got {x_query.shape} and "
            f"{X_ref.shape}"
        )
    if not (np.isfinite(x_query).all() and np.isfinite(X_ref).all()):
        raise ExplainError("x_query and X_ref must be finite; drop or impute missing metrics")
    std = X_ref.std(axis=0)
    safe = np.where(std > 0, std, 1.0)
    return np.where(std > 0, (x_query - X_ref.mean(axis=0)) / safe, 0.0)


def most_salient_feature(
    x_query: np.ndarray,
    X_ref: np.ndarray,
    prediction: int,
    feature_names: Sequence[str] | None = None,
) -> int:
    """Index ``j`` of the query's metric that deviates most in the direction of its prediction.

    Parameters
    ----------
    x_query : (n,) float
        The query grasp's metric values.
    X_ref : (N, n) float
        Reference grasps (the data set being explained) for the mean and standard deviation.
    prediction : {0, 1}
        1 = predicted success (look for the most *better* than average metric), 0 = failure
        (the most *worse* than average).
    feature_names : sequence of n str or None
        Looked up in :data:`HIGHER_IS_BETTER`; None treats every feature as higher-is-better.

    Ties go to the lowest index.
    """
    if prediction not in (0, 1):
        raise ExplainError(f"prediction must be 0 (failure) or 1 (success); got {prediction!r}")
    z = standardised_deviation(x_query, X_ref)
    if feature_names is None:
        signs = np.ones_like(z)
    else:
        if len(feature_names) != z.size:
            raise ExplainError(
                f"{len(feature_names)} feature names for {z.size} features: {list(feature_names)}"
            )
        signs = np.array([1.0 if higher_is_better(f) else -1.0 for f in feature_names])
    direction = 1.0 if prediction == 1 else -1.0
    return int(np.argmax(direction * signs * z))

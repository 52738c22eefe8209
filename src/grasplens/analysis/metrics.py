"""How well analytic quality metrics separate simulated successes from failures (ROC AUC).

The AUC of a metric is the Mann-Whitney probability that a random success scores higher than a
random failure (ties count one half), computed from average ranks; no scikit-learn needed. Only
simulated, non-colliding trials count; ``sim_failure`` follows
:data:`grasplens.analysis.transfer.SIM_FAILURE_POLICIES` (a failure by default). This module does
not compute the metrics; see :func:`grasplens.quality.analytic.quality_table`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np
from scipy.stats import rankdata

from grasplens.analysis.transfer import GROUP_COLUMNS, SIM_FAILURE_POLICIES
from grasplens.errors import AnalysisError
from grasplens.outcomes import COLLISION_OUTCOMES

if TYPE_CHECKING:
    import pandas as pd

__all__ = ["cross_context_auc", "DEFAULT_METRICS", "auc", "metric_auc"]

DEFAULT_METRICS: tuple[str, ...] = ("epsilon", "gws_volume", "sigma_min", "isotropy")


def auc(scores_success: np.ndarray, scores_failure: np.ndarray) -> float:
    """Mann-Whitney AUC: P(score of a success > score of a failure) + P(tie) / 2.

    scores_success : (n1,) float; scores_failure : (n0,) float; no NaN.
    NaN when either is empty.
    """
    s1 = np.asarray(scores_success, dtype=float).ravel()
    s0 = np.asarray(scores_failure, dtype=float).ravel()
    if len(s1) == 0 or len(s0) == 0:
        return math.nan
    ranks = rankdata(np.concatenate([s1, s0]))  # average ranks: ties count half
    u = float(ranks[: len(s1)].sum()) - len(s1) * (len(s1) + 1) / 2.0
    return u / (len(s1) * len(s0))


def metric_auc(
    df: pd.DataFrame,
    metrics: Sequence[str] = DEFAULT_METRICS,
    by: str | Sequence[str] | None = "context",
    *,
    sim_failure: str = "failure",
) -> pd.DataFrame:
    """AUC of each metric against the simulated outcome, per group.

    df : one row per trial with ``outcome`` and the metric columns, e.g.
        :func:`grasplens.quality.analytic.quality_table`'s output.
    metrics : metric columns; higher is taken to mean "more likely to succeed".
    by : grouping column(s), e.g. ``"context"`` or ``["object", "gripper", "preshape",
        "context"]``; None for one overall row.
    sim_failure : ``"failure"`` (default, counts as a failure) or ``"drop"``.

    Rows with a colliding outcome are left out; rows where a metric is NaN are left out of
    that metric only (counted in ``n_nan``). Returns columns ``*by, metric, n, n_success,
    n_failure, n_nan, auc, reason``; ``auc`` is NaN with a reason when only one class remains.

    Raises
    ------
    AnalysisError
        A metric, grouping or ``outcome`` column is missing, or ``sim_failure`` is unknown.
    """
    import pandas as pd

    if sim_failure not in SIM_FAILURE_POLICIES:
        raise AnalysisError(
            f"sim_failure={sim_failure!r}; expected one of {list(SIM_FAILURE_POLICIES)}"
        )
    keys = [] if by is None else [by] if isinstance(by, str) else list(by)
    metrics = [metrics] if isinstance(metrics, str) else list(metrics)
    missing = [c for c in ["outcome", *keys, *metrics] if c not in df.columns]
    if missing:
        raise AnalysisError(
            f"table lacks column(s) {missing}; expected outcome, the grouping columns {keys} "
            f"and the metrics {metrics} (see grasplens.quality.quality_table)"
        )
    outcome = df["outcome"].astype(object)
    keep = ~outcome.isin(COLLISION_OUTCOMES)
    if sim_failure == "drop":
        keep &= outcome != "sim_failure"
    sub = df.loc[keep]
    success = (sub["outcome"].astype(object) == "success").to_numpy()
    groups = sub.groupby(keys, sort=True).indices if keys else {(): np.arange(len(sub))}
    rows = []
    for key, idx in groups.items():
        key = key if isinstance(key, tuple) else (key,)
        for name in metrics:
            values = pd.to_numeric(sub[name].iloc[idx], errors="coerce").to_numpy(dtype=float)
            finite = ~np.isnan(values)
            s = success[idx] & finite
            f = ~success[idx] & finite
            n1, n0 = int(s.sum()), int(f.sum())
            value = auc(values[success[idx] & finite], values[~success[idx] & finite])
            if n1 == 0 and n0 == 0:
                reason = "no simulated trials with this metric"
            elif n1 == 0:
                reason = "only failures: AUC needs both classes"
            elif n0 == 0:
                reason = "only successes: AUC needs both classes"
            else:
                reason = None
            rows.append((*key, name, n1 + n0, n1, n0, int((~finite).sum()), value, reason))
    columns = [*keys, "metric", "n", "n_success", "n_failure", "n_nan", "auc", "reason"]
    return pd.DataFrame.from_records(rows, columns=columns)


def cross_context_auc(
    quality: pd.DataFrame,
    trials: pd.DataFrame,
    source: str,
    metrics: Sequence[str] = DEFAULT_METRICS,
    *,
    sim_failure: str = "failure",
) -> pd.DataFrame:
    """AUC of metrics computed from the ``source`` context's contacts against the outcome of
    the same hypotheses in every context: does a free-floating metric mean anything on a table?

    quality : one row per source trial with (object, gripper, preshape, hypothesis_id) and the
        metric columns (e.g. :func:`grasplens.quality.quality_table` of the source rows).
    trials : the database (all contexts). A hypothesis colliding in the source or the target
        is left out of that pair, as in the transfer analysis.

    Returns :func:`metric_auc`'s columns grouped by (object, gripper, preshape, context), where
    ``context`` is the context whose outcome is predicted (the source itself included).
    """
    import pandas as pd

    keys = [*GROUP_COLUMNS, "hypothesis_id"]
    missing = [c for c in [*keys, *metrics] if c not in quality.columns]
    if missing:
        raise AnalysisError(
            f"quality table lacks column(s) {missing}; expected {keys + list(metrics)}"
        )
    source_rows = trials[trials["context"] == source]
    if source_rows.empty:
        raise AnalysisError(
            f"no trials in source context {source!r}; contexts present: "
            f"{sorted(trials['context'].unique())}"
        )
    simulated = source_rows[~source_rows["outcome"].isin(COLLISION_OUTCOMES)][keys]
    scored = quality[[*keys, *metrics]].merge(simulated, on=keys)
    joined = scored.merge(trials[[*keys, "context", "outcome"]], on=keys)
    if joined.empty:
        return pd.DataFrame(columns=[*GROUP_COLUMNS, "context", "metric", "auc", "reason"])
    return metric_auc(joined, metrics, by=[*GROUP_COLUMNS, "context"], sim_failure=sim_failure)

"""Neighbourhood robustness (seed 001, introduction): the mean success of small perturbations
of a grasp, per context, and how it changes from one context to another.

Works on a neighbourhood database (``grasplens robustness``, or a run built with
``RunConfig.with_neighbourhood``), whose trials carry ``parent_id``. A neighbour that collides
is not a grasp attempt: it is left out of the robustness, as colliding hypotheses are left out
of success rates, and counted.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from grasplens.analysis.transfer import GROUP_COLUMNS
from grasplens.errors import AnalysisError
from grasplens.outcomes import COLLISION_OUTCOMES

if TYPE_CHECKING:
    import pandas as pd

__all__ = ["neighbourhood_robustness", "robustness_per_context", "robustness_transfer"]


def neighbourhood_robustness(df: pd.DataFrame) -> pd.DataFrame:
    """Robustness of each parent hypothesis in each context.

    df : neighbourhood trials with ``parent_id``, ``outcome`` and the group columns.
    Returns one row per (object, gripper, preshape, context, parent_id) with ``n`` neighbours,
    ``n_collision``, ``n_success`` and ``robustness`` = successes / non-colliding neighbours
    (NaN when all collided).
    """
    import pandas as pd

    keys = [*GROUP_COLUMNS, "context", "parent_id"]
    missing = [c for c in [*keys, "outcome"] if c not in df.columns]
    if missing:
        raise AnalysisError(f"trials lack column(s) {missing}; expected a neighbourhood database")
    if df["parent_id"].isna().all():
        raise AnalysisError(
            "no trial has a parent_id: this is not a neighbourhood database "
            "(make one with 'grasplens robustness')"
        )
    rows = df[df["parent_id"].notna()]
    ind = pd.DataFrame(
        {
            "n": 1,
            "n_collision": rows["outcome"].isin(COLLISION_OUTCOMES).astype(np.int64),
            "n_success": (rows["outcome"] == "success").astype(np.int64),
        },
        index=rows.index,
    )
    out = pd.concat([rows[keys], ind], axis=1).groupby(keys, sort=True).sum().reset_index()
    simulated = out["n"] - out["n_collision"]
    out["robustness"] = out["n_success"] / simulated.where(simulated > 0)
    out["parent_id"] = out["parent_id"].astype(np.int64)
    return out


def robustness_per_context(robustness: pd.DataFrame) -> pd.DataFrame:
    """The mean robustness of the parents in each context.

    robustness : :func:`neighbourhood_robustness`'s output.
    Returns one row per (object, gripper, preshape, context), sorted, with ``parents``: the
    parents whose robustness is defined there (a parent all of whose neighbours collided is not
    counted) and ``mean_robustness``: the mean of their robustness (NaN when no parent is
    counted). A context where every neighbour collided keeps its row, with 0 parents.
    """
    keys = [*GROUP_COLUMNS, "context"]
    missing = [c for c in [*keys, "robustness"] if c not in robustness.columns]
    if missing:
        raise AnalysisError(
            f"robustness table lacks column(s) {missing}; expected the output of "
            "neighbourhood_robustness"
        )
    return (
        robustness.groupby(keys, sort=True)["robustness"]
        .agg(parents="count", mean_robustness="mean")
        .reset_index()
    )


def robustness_transfer(robustness: pd.DataFrame, source: str) -> pd.DataFrame:
    """How the robustness of the same parents changes from ``source`` to each other context.

    robustness : :func:`neighbourhood_robustness`'s output.
    Returns one row per (object, gripper, preshape, target) with ``n_parents`` (robustness
    defined in both), ``mean_source``, ``mean_target``, ``mean_abs_change`` and ``pearson``
    (NaN when either side is constant, where a correlation is undefined).
    """
    import pandas as pd

    if source not in set(robustness["context"]):
        raise AnalysisError(
            f"source context {source!r} has no neighbourhood trials; contexts: "
            f"{sorted(robustness['context'].unique())}"
        )
    keys = [*GROUP_COLUMNS, "parent_id"]
    src = robustness[robustness["context"] == source][[*keys, "robustness"]]
    records = []
    for target in sorted(set(robustness["context"]) - {source}):
        tgt = robustness[robustness["context"] == target][[*keys, "robustness"]]
        pairs = src.merge(tgt, on=keys, suffixes=("_source", "_target")).dropna()
        for group, g in pairs.groupby(list(GROUP_COLUMNS), sort=True):
            a, b = g["robustness_source"].to_numpy(), g["robustness_target"].to_numpy()
            defined = len(a) > 1 and a.std() > 0 and b.std() > 0
            records.append(
                {
                    **dict(zip(GROUP_COLUMNS, group, strict=True)),
                    "source": source,
                    "target": target,
                    "n_parents": len(a),
                    "mean_source": float(a.mean()),
                    "mean_target": float(b.mean()),
                    "mean_abs_change": float(np.abs(a - b).mean()),
                    "pearson": float(np.corrcoef(a, b)[0, 1]) if defined else float("nan"),
                }
            )
    columns = [*GROUP_COLUMNS, "source", "target", "n_parents", "mean_source", "mean_target",
               "mean_abs_change", "pearson"]  # fmt: skip
    return pd.DataFrame.from_records(records, columns=columns)

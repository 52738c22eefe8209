"""How well grasp outcomes in one simulation context predict those in another (the
context-transfer paper, :data:`PAPER_SHORT`, §2).

The same grasp hypotheses, tried in a *source* context (e.g. ``free_float``) and a *target*
context (e.g. ``table:0``), give one 2 x 2 confusion matrix per (object, gripper, preshape)
(the paper's Table 1): TP = success in both, FN = failed in the source but succeeded in the target,
FP = succeeded in the source but failed in the target, TN = failed in both. Transferability is the
Matthews correlation coefficient of that matrix (eq. 1) and TP / (TP + FP), the chance that a
success in the source is also a success in the target. Undefined values are ``None`` (NaN in
DataFrames), never 0 and never an exception. This module does not render tables; see
:mod:`grasplens.analysis.tables`.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from grasplens.errors import AnalysisError
from grasplens.outcomes import COLLISION_OUTCOMES

if TYPE_CHECKING:
    import pandas as pd

__all__ = [
    "GROUP_COLUMNS",
    "PAPER_SHORT",
    "PAPER_TITLE",
    "SIM_FAILURE_POLICIES",
    "Confusion",
    "confusion",
    "mcc",
    "precision",
    "transfer_table",
]

#: The paper this analysis comes from, by the short name and title users read (the same as
#: ``grasplens.report.papers.PAPERS["seed001"]``, which this layer cannot import; a test checks).
PAPER_SHORT = "Context transfer of grasp databases"
PAPER_TITLE = "Context transferability of simulated grasp databases"

#: One confusion matrix per combination of these.
GROUP_COLUMNS: tuple[str, ...] = ("object", "gripper", "preshape")

#: What ``sim_failure`` trials (MuJoCo warning, NaN, divergence) become in an analysis:
#: ``"failure"`` counts them as failed grasps (the simulator could not hold the object either);
#: ``"drop"`` leaves the hypothesis out, like a collision, and counts it in ``n_sim_failure``.
SIM_FAILURE_POLICIES: tuple[str, ...] = ("failure", "drop")

_COUNT_COLUMNS = ("tp", "fn", "fp", "tn")


def _count(name: str, value: object) -> int:
    # bool is an Integral but a count of True is a bug in the caller, not a count.
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise AnalysisError(
            f"{name}={value!r} ({type(value).__name__}); expected a non-negative integer count"
        )
    if value < 0:
        raise AnalysisError(f"{name}={value}; expected a non-negative integer count")
    return int(value)


def mcc(tp: int, fn: int, fp: int, tn: int) -> float | None:
    """Matthews correlation coefficient of a confusion matrix (seed 001, eq. 1).

    ``(TP·TN − FP·FN) / sqrt((TP+FP)(TP+FN)(TN+FP)(TN+FN))``, in [-1, 1]. ``None`` when any of
    the four factors of the denominator is zero (a row or column of the matrix is empty), which
    the paper prints as ``-``.

    Raises
    ------
    AnalysisError
        A count is negative or not an integer.
    """
    tp, fn, fp, tn = (_count(n, v) for n, v in zip(_COUNT_COLUMNS, (tp, fn, fp, tn), strict=True))
    factors = (tp + fp, tp + fn, tn + fp, tn + fn)
    if 0 in factors:
        return None
    # Python ints: exact numerator and product, no overflow for large databases.
    return (tp * tn - fp * fn) / math.sqrt(math.prod(factors))


def precision(tp: int, fp: int) -> float | None:
    """TP / (TP + FP): the chance that a success in the source is also one in the target.

    ``None`` when TP + FP = 0 (nothing succeeded in the source).

    Raises
    ------
    AnalysisError
        A count is negative or not an integer.
    """
    tp, fp = _count("tp", tp), _count("fp", fp)
    if tp + fp == 0:
        return None
    return tp / (tp + fp)


@dataclass(frozen=True)
class Confusion:
    """One 2 x 2 transfer confusion matrix (seed 001, Table 1).

    tp : success in source and target.
    fn : failure in source, success in target.
    fp : success in source, failure in target.
    tn : failure in both.

    The paper's Table 3 prints a cell as ``[[tp, fn], [fp, tn]]``: rows are the target's
    success / failure, columns the source's success / failure.
    """

    tp: int
    fn: int
    fp: int
    tn: int

    def __post_init__(self) -> None:
        for name in _COUNT_COLUMNS:
            object.__setattr__(self, name, _count(name, getattr(self, name)))

    @property
    def n(self) -> int:
        """Hypotheses counted (TP + FN + FP + TN)."""
        return self.tp + self.fn + self.fp + self.tn

    @property
    def mcc(self) -> float | None:
        """See :func:`mcc`; ``None`` when undefined."""
        return mcc(self.tp, self.fn, self.fp, self.tn)

    @property
    def precision(self) -> float | None:
        """See :func:`precision`; ``None`` when undefined."""
        return precision(self.tp, self.fp)

    def matrix(self) -> np.ndarray:
        """(2, 2) int: ``[[tp, fn], [fp, tn]]``, laid out like a cell of seed 001's Table 3."""
        return np.array([[self.tp, self.fn], [self.fp, self.tn]], dtype=np.int64)


def _check_columns(df: pd.DataFrame) -> None:
    needed = [*GROUP_COLUMNS, "context", "hypothesis_id", "outcome"]
    missing = [c for c in needed if c not in df.columns]
    if missing:
        raise AnalysisError(
            f"trials table lacks column(s) {missing}; expected a frame from "
            "grasplens.database.read()"
        )


def _check_trials(df: pd.DataFrame, source: str, targets: Sequence[str]) -> None:
    _check_columns(df)
    present = sorted(df["context"].unique().tolist())
    for name in (source, *targets):
        if name not in present:
            raise AnalysisError(f"context {name!r} has no trials; contexts in the table: {present}")
    for name in targets:
        if name == source:
            raise AnalysisError(
                f"target context {name!r} is the source context; pick a different one"
            )
    keys = [*GROUP_COLUMNS, "context", "hypothesis_id"]
    dup = df.duplicated(subset=keys)
    if dup.any():
        first = df.loc[dup, keys].iloc[0].to_dict()
        raise AnalysisError(
            f"{int(dup.sum())} duplicated trial(s), e.g. {first}; expected one row per "
            "(object, gripper, preshape, context, hypothesis_id)"
        )


def _check_policy(sim_failure: str) -> None:
    if sim_failure not in SIM_FAILURE_POLICIES:
        raise AnalysisError(
            f"sim_failure={sim_failure!r}; expected one of {list(SIM_FAILURE_POLICIES)}"
        )


def _confusion_unchecked(
    df: pd.DataFrame, source: str, target: str, sim_failure: str
) -> pd.DataFrame:
    import pandas as pd

    keys = [*GROUP_COLUMNS, "hypothesis_id"]
    src = df.loc[df["context"] == source, [*keys, "outcome"]]
    tgt = df.loc[df["context"] == target, [*keys, "outcome"]]
    pairs = src.merge(tgt, on=keys, how="outer", suffixes=("_src", "_tgt"), indicator=True)
    o_src = pairs["outcome_src"].astype(object)
    o_tgt = pairs["outcome_tgt"].astype(object)
    paired = (pairs["_merge"] == "both").to_numpy()
    # Not in place: with copy-on-write, to_numpy() may hand back read-only views.
    either = o_src.isin(COLLISION_OUTCOMES) | o_tgt.isin(COLLISION_OUTCOMES)
    collides = paired & either.to_numpy()
    simfail = ((o_src == "sim_failure") | (o_tgt == "sim_failure")).to_numpy()
    simfail = paired & ~collides & simfail
    keep = paired & ~collides
    if sim_failure == "drop":
        keep = keep & ~simfail
    s = (o_src == "success").to_numpy()
    t = (o_tgt == "success").to_numpy()
    flags = pd.DataFrame(
        {
            "tp": keep & s & t,
            "fn": keep & ~s & t,
            "fp": keep & s & ~t,
            "tn": keep & ~s & ~t,
            "n_dropped": collides,
            "n_sim_failure": simfail,
            "n_unpaired": ~paired,
        },
        index=pairs.index,
    ).astype(np.int64)
    groups = list(GROUP_COLUMNS)
    counts = pd.concat([pairs[groups], flags], axis=1).groupby(groups, sort=True).sum()
    counts = counts.reset_index()
    counts.insert(0, "target", target)
    counts.insert(0, "source", source)
    counts["n"] = counts[list(_COUNT_COLUMNS)].sum(axis=1).astype(np.int64)
    cells = counts[list(_COUNT_COLUMNS)].to_numpy()
    counts["mcc"] = np.array([_nan_if_none(mcc(*map(int, c))) for c in cells], dtype=float).reshape(
        -1
    )
    counts["precision"] = np.array(
        [_nan_if_none(precision(int(c[0]), int(c[2]))) for c in cells], dtype=float
    ).reshape(-1)
    return counts


def _nan_if_none(value: float | None) -> float:
    return math.nan if value is None else value


def confusion(
    df: pd.DataFrame, source: str, target: str, *, sim_failure: str = "failure"
) -> pd.DataFrame:
    """Confusion matrices from ``source`` to ``target``, one per (object, gripper, preshape).

    Rows of the two contexts are joined on (object, gripper, preshape, hypothesis_id). A
    hypothesis whose outcome is ``collision`` or ``object_collision`` in *either* context is left
    out (seed 001, §5.3) and counted in ``n_dropped``. Success is ``outcome == "success"``; every
    other simulated outcome (``caged``, ``failure_missed``, ``failure_dropped`` and, by default,
    ``sim_failure``) is a failure. With ``sim_failure="drop"`` a hypothesis that is a
    ``sim_failure`` in either context is left out instead. Either way ``n_sim_failure`` counts the
    non-colliding hypotheses that were a ``sim_failure`` in either context, so the choice can be
    judged. A hypothesis tried in only one of the two contexts is counted in ``n_unpaired``.

    Parameters
    ----------
    df
        Trials, as from :func:`grasplens.database.read`: at least ``object``, ``gripper``,
        ``preshape``, ``context``, ``hypothesis_id``, ``outcome``.
    source, target
        Context names, e.g. ``"free_float"`` and ``"table:0"``.
    sim_failure
        ``"failure"`` (default) or ``"drop"``; see :data:`SIM_FAILURE_POLICIES`.

    Returns
    -------
    pandas.DataFrame
        One row per (object, gripper, preshape) seen in either context, sorted, with columns
        ``source, target, object, gripper, preshape, tp, fn, fp, tn, n_dropped, n_sim_failure,
        n_unpaired, n, mcc, precision``. ``mcc`` and ``precision`` are float, NaN where undefined
        (see :func:`mcc`, :func:`precision`); :func:`grasplens.analysis.tables.to_json_dict`
        writes those as null.

    Raises
    ------
    AnalysisError
        A needed column is missing, a context has no trials, ``source == target``, a trial is
        duplicated, or ``sim_failure`` is unknown.
    """
    _check_policy(sim_failure)
    _check_trials(df, source, [target])
    return _confusion_unchecked(df, source, target, sim_failure)


def transfer_table(
    df: pd.DataFrame,
    source: str,
    targets: Sequence[str] | None = None,
    *,
    sim_failure: str = "failure",
) -> pd.DataFrame:
    """:func:`confusion` for each target context, stacked (``target`` column first in the sort).

    ``targets`` defaults to every context in ``df`` other than ``source``, sorted.

    Raises
    ------
    AnalysisError
        As :func:`confusion`, or ``df`` has no context besides ``source``.
    """
    import pandas as pd

    _check_policy(sim_failure)
    if targets is None:
        _check_trials(df, source, [])
        targets = sorted(c for c in df["context"].unique().tolist() if c != source)
        if not targets:
            raise AnalysisError(
                f"the trials table has only context {source!r}; a transfer needs a second one"
            )
    else:
        targets = list(targets)
        _check_trials(df, source, targets)
    frames = [_confusion_unchecked(df, source, t, sim_failure) for t in targets]
    return pd.concat(frames, ignore_index=True)

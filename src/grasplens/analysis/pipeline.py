"""Analyses of whole database folders: what ``grasplens transfer`` and the report compute.

Joins the database reader, the object models a run used (for centres of mass) and the analysis
functions; the functions it calls work on plain DataFrames and are the place to look for the
definitions.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, TypeAlias

import numpy as np
import pandas as pd

from grasplens.analysis.metrics import DEFAULT_METRICS, cross_context_auc
from grasplens.errors import AnalysisError

if TYPE_CHECKING:
    from grasplens.objects.model import ObjectModel

__all__ = ["load_trials", "run_objects", "source_metric_auc"]

Outs: TypeAlias = str | os.PathLike[str] | Sequence[str | os.PathLike[str]]


def _as_list(outs: Outs) -> list[Path]:
    return [Path(outs)] if isinstance(outs, (str, os.PathLike)) else [Path(o) for o in outs]


def load_trials(outs: Outs) -> pd.DataFrame:
    """The trials of one or several databases (e.g. one per object) as one DataFrame.

    Raises AnalysisError when two databases hold the same (object, gripper, preshape, context,
    hypothesis_id): their hypotheses could not be told apart.
    """
    from grasplens.database import read

    frames = [read(out) for out in _as_list(outs)]
    df = pd.concat(frames, ignore_index=True) if len(frames) > 1 else frames[0]
    keys = ["object", "gripper", "preshape", "context", "hypothesis_id"]
    dup = df.duplicated(keys)
    if dup.any():
        first = df.loc[dup, keys].iloc[0].to_dict()
        raise AnalysisError(
            f"the databases {[str(o) for o in _as_list(outs)]} overlap: {int(dup.sum())} trials "
            f"appear twice (first: {first}); give each object's database once"
        )
    return df


def run_objects(outs: Outs) -> dict[str, ObjectModel]:
    """{object name: ObjectModel} of the objects the runs simulated, loaded as they were."""
    from grasplens.runner.config import load_run_config, load_run_objects

    models: dict[str, ObjectModel] = {}
    for out in _as_list(outs):
        for model in load_run_objects(load_run_config(out)):
            models.setdefault(model.name, model)
    return models


def source_metric_auc(
    outs: Outs, source: str, metrics: Sequence[str] = DEFAULT_METRICS
) -> pd.DataFrame:
    """AUC of analytic metrics computed from the ``source`` context's contacts against the
    outcomes of the same hypotheses in each context (see :func:`cross_context_auc`).

    The friction cone uses each run's object-finger friction; the torque scale is the object's
    largest vertex distance from its centre of mass, so grasps of one object compare on one
    scale.
    """
    from grasplens.quality.analytic import quality_table
    from grasplens.runner.config import load_run_config

    trials = load_trials(outs)
    models = run_objects(outs)
    friction_of = {str(out): float(load_run_config(out).friction) for out in _as_list(outs)}
    frictions = set(friction_of.values())
    if len(frictions) != 1:
        raise AnalysisError(
            f"the databases use different object friction ({friction_of}); expected one "
            "friction for the friction cones: analyse them separately"
        )
    com = {name: np.asarray(m.com) for name, m in models.items()}
    radius = {
        name: float(np.linalg.norm(m.mesh.vertices - m.com, axis=1).max())
        for name, m in models.items()
    }
    rows = trials[trials["context"] == source]
    quality = quality_table(rows, com, mu=frictions.pop(), radius=radius)
    quality["hypothesis_id"] = rows["hypothesis_id"].to_numpy()
    return cross_context_auc(quality, trials, source, metrics)

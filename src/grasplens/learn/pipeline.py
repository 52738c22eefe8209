"""Training from files: the tables ``grasplens train`` reads and the folder it writes.

A training table comes from grasp databases (simulated, non-colliding trials whose metrics are
defined; label = outcome is ``success``) or from a CSV/Parquet table such as the one
``grasplens metrics`` writes for annotated photos (a ``label`` column, or ``outcome``).
"""

from __future__ import annotations

import json
import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from grasplens.errors import LearnError
from grasplens.learn.evaluation import EvaluationResult, train_and_evaluate
from grasplens.learn.persistence import save_model
from grasplens.learn.plots import confusion_figure, roc_figure
from grasplens.outcomes import COLLISION_OUTCOMES

__all__ = ["grasp_key", "training_table", "train_to_folder"]

TABLE_SUFFIXES = (".csv", ".parquet")


def grasp_key(row) -> str:
    """The id of a simulated grasp across databases: ``object/gripper/preshape/context/id``."""
    return f"{row.object}/{row.gripper}/{row.preshape}/{row.context}/{int(row.hypothesis_id)}"


def _read_table(path: Path) -> pd.DataFrame:
    try:
        return pd.read_csv(path) if path.suffix.lower() == ".csv" else pd.read_parquet(path)
    except Exception as exc:  # parser errors of either format
        raise LearnError(f"cannot read table '{path}': {exc}") from exc


def training_table(
    sources: Sequence[str | os.PathLike[str]], features: Sequence[str], context: str | None = None
) -> pd.DataFrame:
    """One row per grasp with the ``features`` and ``label`` (1 success, 0 failure), indexed by
    a grasp id (:func:`grasp_key` for database rows, ``id`` or the row number for tables).

    sources : database folders and/or .csv/.parquet files. context : keep database trials of
    this context only (default: all).
    """
    frames = []
    db_folders = []
    for source in map(Path, sources):
        if source.suffix.lower() in TABLE_SUFFIXES:
            table = _read_table(source)
            if "label" not in table and "outcome" not in table:
                raise LearnError(
                    f"table '{source}' has no 'label' or 'outcome' column; expected the outcome "
                    "of each grasp (label: 1/true = success)"
                )
            if "label" not in table:
                table["label"] = (table["outcome"] == "success").astype(int)
            table["label"] = table["label"].map(
                lambda v: np.nan if pd.isna(v) else int(v in (1, True, "1", "true", "success"))
            )
            ids = table["id"].astype(str) if "id" in table else table.index.astype(str)
            frames.append(table.set_index(pd.Index(f"{source.name}/{i}" for i in ids)))
        else:
            db_folders.append(source)
    if db_folders:
        from grasplens.analysis.pipeline import load_trials

        trials = load_trials(db_folders)
        trials = trials[~trials["outcome"].isin(COLLISION_OUTCOMES)]
        if context is not None:
            trials = trials[trials["context"] == context]
        trials = trials.assign(label=(trials["outcome"] == "success").astype(int))
        frames.append(trials.set_index(pd.Index([grasp_key(r) for r in trials.itertuples()])))
    table = pd.concat(frames) if len(frames) > 1 else frames[0]
    missing = [f for f in features if f not in table.columns]
    if missing:
        raise LearnError(
            f"feature column(s) {missing} not in the training data; available: "
            f"{sorted(c for c in table.columns if table[c].dtype.kind == 'f')}"
        )
    return table


def train_to_folder(
    table: pd.DataFrame,
    features: Sequence[str],
    models: Sequence[str],
    out: str | os.PathLike[str],
    *,
    test_size: float = 0.3,
    random_state: int = 0,
) -> EvaluationResult:
    """Train and evaluate ``models``; write ``out/<model>.skops`` (and ``threshold.json``),
    ``roc.png``, ``confusion.png`` and ``evaluation.json``."""
    from grasplens.report.plots import save_png

    result = train_and_evaluate(
        table, features, label="label", models=models, test_size=test_size,
        random_state=random_state,
    )  # fmt: skip
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    for name, model in result.models.items():
        save_model(model, out / f"{name}.skops")
        if name == "threshold":
            save_model(model, out / "threshold.json")
    save_png(roc_figure(result), out / "roc.png")
    confusion_model = "threshold" if "threshold" in result.models else next(iter(result.models))
    save_png(confusion_figure(result, model=confusion_model), out / "confusion.png")
    report = {"features": list(features), **json.loads(result.to_json())}
    (out / "evaluation.json").write_text(json.dumps(report, indent=2))
    return result

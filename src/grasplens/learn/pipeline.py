"""Training from files: the tables ``grasplens train`` reads and the folder it writes.

A training table comes from grasp databases (simulated, non-colliding trials whose metrics are
defined; label = outcome is ``success``) or from a CSV/Parquet table such as the one
``grasplens metrics`` writes for annotated photos (a ``label`` column, or ``outcome``). A
simulated grasp is named across databases by its :class:`GraspKey`
(``object/gripper/preshape/context/id``), the one format ``grasplens explain`` reads back.
"""

from __future__ import annotations

import json
import os
import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from grasplens._files import write_atomic
from grasplens.errors import LearnError
from grasplens.figures import save_png
from grasplens.learn.evaluation import EvaluationResult, train_and_evaluate
from grasplens.learn.persistence import save_model
from grasplens.learn.plots import confusion_figure, roc_figure
from grasplens.outcomes import COLLISION_OUTCOMES

__all__ = ["GraspKey", "drop_unlabelled", "grasp_key", "training_table", "train_to_folder"]

TABLE_SUFFIXES = (".csv", ".parquet")

_KEY_FORM = "object/gripper/preshape/context/id"
_NAME_FIELDS = ("object", "gripper", "preshape", "context")
_MAX_ID = 2**63 - 1  # hypothesis ids are stored as int64
_ESCAPED = re.compile("%(25|2F)", re.IGNORECASE)


def _escape(name: str) -> str:
    return name.replace("%", "%25").replace("/", "%2F")


def _unescape(part: str) -> str:
    return _ESCAPED.sub(lambda m: "%" if m.group(1) == "25" else "/", part)


@dataclass(frozen=True)
class GraspKey:
    """The id of one simulated grasp across databases: ``object/gripper/preshape/context/id``.

    The index of the training table ``grasplens train`` reads (:func:`training_table`) and the
    grasp ids ``grasplens explain --grasp`` takes. A ``/`` or ``%`` inside a name (a context
    file's or a user gripper's name may hold one) is written ``%2F`` / ``%25``, so every key
    parses back to the names it was made from; other names are written as they are.

    object, gripper, preshape, context : the names trials are stored under (non-empty).
    hypothesis_id : 0 .. 2**63 - 1.
    """

    object: str
    gripper: str
    preshape: str
    context: str
    hypothesis_id: int

    def __post_init__(self) -> None:
        for name in _NAME_FIELDS:
            value = getattr(self, name)
            if not isinstance(value, str) or not value:
                raise LearnError(
                    f"grasp key {name} {value!r} is not a name; expected a non-empty string"
                )
        hid = self.hypothesis_id
        if isinstance(hid, bool) or not isinstance(hid, int) or not 0 <= hid <= _MAX_ID:
            raise LearnError(
                f"grasp key hypothesis_id {hid!r} is invalid; expected an integer from 0 to "
                f"{_MAX_ID}"
            )

    @classmethod
    def from_row(cls, row: Any) -> GraspKey:
        """The key of a trials-table row (any object with the five key attributes)."""
        return cls(
            str(row.object), str(row.gripper), str(row.preshape), str(row.context),
            int(row.hypothesis_id),
        )  # fmt: skip

    def format(self) -> str:
        """``object/gripper/preshape/context/id``, names escaped (see the class)."""
        names = "/".join(_escape(getattr(self, name)) for name in _NAME_FIELDS)
        return f"{names}/{self.hypothesis_id}"

    @classmethod
    def parse(cls, text: str) -> GraspKey:
        """The key :meth:`format` wrote.

        Raises
        ------
        LearnError
            ``text`` is not five ``/``-separated parts with non-empty names and a decimal id
            (a photo's id such as ``metrics.csv/3`` is not a simulated grasp).
        """
        parts = text.split("/") if isinstance(text, str) else []
        hid = parts[-1] if len(parts) == 5 else ""
        if not (hid.isascii() and hid.isdigit() and int(hid) <= _MAX_ID and all(parts[:4])):
            raise LearnError(
                f"grasp {text!r} is not a simulated grasp; expected {_KEY_FORM} (names not "
                f"empty, id an integer from 0 to {_MAX_ID}; a '/' inside a name written %2F)"
            )
        obj, gripper, preshape, context = map(_unescape, parts[:4])
        return cls(obj, gripper, preshape, context, int(hid))

    def __str__(self) -> str:
        return self.format()


def grasp_key(row: Any) -> str:
    """The formatted :class:`GraspKey` of a trials-table row."""
    return GraspKey.from_row(row).format()


def _read_table(path: Path) -> pd.DataFrame:
    try:
        return pd.read_csv(path) if path.suffix.lower() == ".csv" else pd.read_parquet(path)
    except Exception as exc:  # parser errors of either format
        raise LearnError(f"cannot read table '{path}': {exc}") from exc


#: How a table's ``label`` may spell an outcome (case and surrounding spaces ignored).
_LABEL_WORDS = {"1": 1, "true": 1, "success": 1, "1.0": 1, "0": 0, "false": 0, "failure": 0,
                "0.0": 0}  # fmt: skip


def _labels(values: pd.Series, source: Path) -> pd.Series:
    """``values`` as 1 (success), 0 (failure) or NaN (missing: an entry `metrics` could not
    measure); LearnError naming the row and the value for anything else."""

    def code(value: Any) -> float:
        if value is None or (isinstance(value, float) and np.isnan(value)) or value is pd.NA:
            return np.nan
        return float(_LABEL_WORDS.get(str(value).strip().lower(), -1))

    coded = values.astype(object).map(code).astype(float)
    bad = coded.to_numpy() == -1
    if bad.any():
        row = int(np.flatnonzero(bad)[0])
        raise LearnError(
            f"table '{source}': row {row} has label {values.iloc[row]!r}"
            + (f" (and {int(bad.sum()) - 1} more rows)" if bad.sum() > 1 else "")
            + "; expected 1/true/success or 0/false/failure (or empty for an unmeasured grasp)"
        )
    return coded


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
            table["label"] = _labels(table["label"], source)
            ids = table["id"].astype(str) if "id" in table else table.index.astype(str)
            frames.append(table.set_index(pd.Index(f"{source.name}/{i}" for i in ids)))
        else:
            db_folders.append(source)
    if db_folders:
        from grasplens.analysis.pipeline import load_trials

        trials = load_trials(db_folders)
        trials = trials[~trials["outcome"].isin(COLLISION_OUTCOMES)]
        if context is not None:
            held = sorted(str(c) for c in trials["context"].unique())
            if context not in held:
                raise LearnError(
                    f"--context {context!r}: no simulated trials of that context in "
                    f"{', '.join(repr(str(d)) for d in db_folders)}; expected one of "
                    f"{', '.join(held) or 'none (no simulated trials)'}"
                )
            trials = trials[trials["context"] == context]
        trials = trials.assign(label=(trials["outcome"] == "success").astype(int))
        frames.append(trials.set_index(pd.Index([grasp_key(r) for r in trials.itertuples()])))
    table = pd.concat(frames) if len(frames) > 1 else frames[0]
    missing = [f for f in features if f not in table.columns]
    if missing:
        raise LearnError(
            f"feature column(s) {missing} not in the training data; available: "
            f"{sorted(c for c in table.columns if table[c].dtype.kind == 'f' and c != 'label')}"
        )
    return table


def drop_unlabelled(table: pd.DataFrame, label: str = "label") -> tuple[pd.DataFrame, list[str]]:
    """``table`` without its rows whose ``label`` is missing (NaN), and those rows' grasp ids.

    ``grasplens metrics`` keeps a row with an ``error`` and no label for an annotation entry it
    cannot measure; training skips such rows instead of refusing the file. A table without a
    ``label`` column comes back as it is.
    """
    if label not in table.columns:
        return table, []
    missing = table[label].isna().to_numpy()
    return table.loc[~missing], [str(i) for i in table.index[missing]]


def train_to_folder(
    table: pd.DataFrame,
    features: Sequence[str],
    models: Sequence[str],
    out: str | os.PathLike[str],
    *,
    test_size: float = 0.3,
    random_state: int = 0,
    progress: Callable[[int, int], None] | None = None,
) -> EvaluationResult:
    """Train and evaluate ``models``; write ``out/<model>.skops`` (and ``threshold.json``),
    ``roc.png``, ``confusion.png`` and ``evaluation.json``, each replaced atomically.

    progress : called as ``progress(done, total)`` after each model is fitted, each is saved and
    each plot is drawn (``total = 2 * len(models) + 2``).
    """
    total = 2 * len(models) + 2

    def step(done: int) -> None:
        if progress is not None:
            progress(done, total)

    step(0)
    result = train_and_evaluate(
        table, features, label="label", models=models, test_size=test_size,
        random_state=random_state, progress=lambda done, _: step(done),
    )  # fmt: skip
    out = Path(out)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise LearnError(f"cannot make the models folder '{out}': {exc.strerror or exc}") from exc
    done = len(result.models)
    for name, model in result.models.items():
        save_model(model, out / f"{name}.skops")
        if name == "threshold":
            save_model(model, out / "threshold.json")
        done += 1
        step(done)
    save_png(roc_figure(result), out / "roc.png")
    step(done + 1)
    confusion_model = "threshold" if "threshold" in result.models else next(iter(result.models))
    save_png(confusion_figure(result, model=confusion_model), out / "confusion.png")
    step(done + 2)
    report = {"features": list(features), **json.loads(result.to_json())}
    try:
        write_atomic(out / "evaluation.json", json.dumps(report, indent=2))
    except OSError as exc:
        raise LearnError(f"cannot write '{out / 'evaluation.json'}': {exc}") from exc
    return result

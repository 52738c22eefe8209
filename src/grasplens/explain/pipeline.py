"""Explanations of simulated grasps, with pictures: what ``grasplens explain`` writes.

The metrics come from the database; the pictures come from simulating the same hypothesis
again up to the end of closing (trials are deterministic; the replay is
:func:`grasplens.runner.replay.stored_grasp`) and rendering it from below the table, as seed
000's camera saw its grasps. Grasps are named by :class:`grasplens.learn.pipeline.GraspKey`.
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from grasplens._files import write_atomic
from grasplens.errors import ExplainError, LearnError
from grasplens.explain.explanation import Explanation, explain, explain_all_failures
from grasplens.explain.images import explanation_figure
from grasplens.figures import save_png
from grasplens.learn.pipeline import GraspKey

__all__ = ["grasp_picture", "explain_to_folder"]


def _simulated(key: str) -> GraspKey | None:
    """The key of a simulated grasp; None for any other id (a photo's ``metrics.csv/3``)."""
    try:
        return GraspKey.parse(key)
    except LearnError:
        return None


def _database_of(key: GraspKey, outs: Sequence[Path]) -> Path:
    """The database holding the grasp ``key``."""
    from grasplens.database import read

    for out in outs:
        rows = read(
            out,
            columns=["hypothesis_id"],
            filters=[("object", "=", key.object), ("gripper", "=", key.gripper),
                     ("context", "=", key.context), ("preshape", "=", key.preshape),
                     ("hypothesis_id", "=", key.hypothesis_id)],
        )  # fmt: skip
        if len(rows):
            return out
    raise ExplainError(
        f"grasp {key.format()!r} is in none of the databases {[str(o) for o in outs]}; pass the "
        "database it was simulated in"
    )


def grasp_picture(outs: Sequence[str | os.PathLike[str]], key: str, size: int = 320) -> np.ndarray:
    """(H, W, 3) uint8 bottom view of the simulated grasp ``key`` (a formatted
    :class:`~grasplens.learn.pipeline.GraspKey`), re-simulated up to the end of closing.

    Raises
    ------
    ExplainError
        ``key`` is not a simulated grasp's key, or no database in ``outs`` holds it.
    """
    from grasplens.runner.replay import stored_grasp
    from grasplens.sim.render import render_bottom_view
    from grasplens.sim.trial import close_grasp

    try:
        grasp = GraspKey.parse(key)
    except LearnError as exc:
        raise ExplainError(str(exc)) from exc
    out = _database_of(grasp, [Path(o) for o in outs])
    replay = stored_grasp(out, grasp.object, grasp.context, grasp.preshape, grasp.hypothesis_id)
    close_grasp(replay.scene, replay.pose_obj_tcp, grasp.preshape)
    return render_bottom_view(replay.scene, width=size, height=size)


def explain_to_folder(
    model: Any,
    table: pd.DataFrame,
    features: Sequence[str],
    out: str | os.PathLike[str],
    *,
    grasps: Sequence[str] = (),
    all_failures: bool = False,
    limit: int | None = None,
    databases: Sequence[str | os.PathLike[str]] = (),
    progress: Callable[[int, int], None] | None = None,
) -> list[Explanation]:
    """Explain ``grasps`` (ids from ``table``'s index) or every predicted failure; write
    ``out/<n>.json`` and ``out/<n>.png`` per explanation and ``out/explanations.json``.

    table : the grasps' metrics (rows with non-finite features are left out: they cannot be
        explained by those metrics). databases : where simulated grasps come from, for their
        pictures; without them (or for photos) the pictures are left empty. progress : called
        as ``progress(done, total)`` after each explanation is drawn and written.
    """
    usable = table[np.isfinite(table[list(features)].to_numpy(dtype=float)).all(axis=1)]
    ids = [str(i) for i in usable.index]
    if all_failures:
        explanations = explain_all_failures(model, usable[list(features)], ids, features)
    else:
        unknown = [g for g in grasps if g not in ids]
        if unknown:
            example = f" (ids look like {ids[0]!r})" if ids else ""
            raise ExplainError(
                f"grasp(s) {unknown} not among the {len(ids)} grasps with finite "
                f"{list(features)}{example}"
            )
        explanations = [explain(model, usable[list(features)], ids, g, features) for g in grasps]
    if limit is not None:
        explanations = explanations[:limit]
    folder = Path(out)
    folder.mkdir(parents=True, exist_ok=True)
    records = []
    if progress is not None:
        progress(0, len(explanations))
    for n, exp in enumerate(explanations):
        images = {}
        if databases:
            for which, key in (("query", exp.query_id), ("alternative", exp.alternative_id)):
                if _simulated(key) is not None:  # photos have no simulation to replay
                    images[which] = grasp_picture(databases, key)
        fig = explanation_figure(
            exp, query_image=images.get("query"), alternative_image=images.get("alternative")
        )
        save_png(fig, folder / f"{n:03d}.png")
        _write_text(folder / f"{n:03d}.json", exp.to_json())
        records.append({"png": f"{n:03d}.png", **json.loads(exp.to_json())})
        if progress is not None:
            progress(n + 1, len(explanations))
    _write_text(folder / "explanations.json", json.dumps(records, indent=2))
    return explanations


def _write_text(path: Path, text: str) -> None:
    try:
        write_atomic(path, text)
    except OSError as exc:
        raise ExplainError(f"cannot write {str(path)!r}: {exc}") from exc

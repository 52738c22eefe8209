"""Explanations of simulated grasps, with pictures: what ``grasplens explain`` writes.

The metrics come from the database; the pictures come from simulating the same hypothesis
again up to the end of closing (trials are deterministic) and rendering it from below the
table, as seed 000's camera saw its grasps.
"""

from __future__ import annotations

import json
import os
from collections.abc import Sequence
from functools import lru_cache
from pathlib import Path

import numpy as np
import pandas as pd

from grasplens.errors import ExplainError
from grasplens.explain.explanation import Explanation, explain, explain_all_failures
from grasplens.explain.images import explanation_figure

__all__ = ["grasp_picture", "explain_to_folder"]


def _grasp_key_parts(key: str) -> tuple[str, str, str, str, str] | None:
    """(object, gripper, preshape, context, id) of a simulated grasp's key; None for any other
    id (a photo's ``metrics.csv/3``)."""
    parts = key.split("/")
    if len(parts) != 5 or not parts[4].isdigit():
        return None
    obj, gripper, preshape, context, hid = parts
    return obj, gripper, preshape, context, hid


def _database_of(key: str, outs: Sequence[Path]) -> Path:
    """The database holding the grasp ``object/gripper/preshape/context/id``."""
    from grasplens.database import read

    parts = _grasp_key_parts(key)
    if parts is None:
        raise ExplainError(
            f"grasp {key!r} is not a simulated grasp; expected object/gripper/preshape/context/id"
        )
    obj, gripper, preshape, context, hid = parts
    for out in outs:
        rows = read(
            out,
            columns=["hypothesis_id"],
            filters=[("object", "=", obj), ("gripper", "=", gripper), ("context", "=", context),
                     ("preshape", "=", preshape), ("hypothesis_id", "=", int(hid))],
        )  # fmt: skip
        if len(rows):
            return out
    raise ExplainError(
        f"grasp {key!r} is in none of the databases {[str(o) for o in outs]}; pass the database "
        "it was simulated in"
    )


@lru_cache(maxsize=16)
def _replay_scene(out: str, obj_name: str, context: str):
    """(run config, object, compiled scene) of one database's object in one context, built once
    however many pictures are taken in it (close_grasp resets the scene each time)."""
    from grasplens.runner.config import load_run_config

    plan = load_run_config(out).resolve()
    index = plan.object_names.index(obj_name)
    return plan.config, plan.objects[index], plan.build_scene(index, context)


def grasp_picture(outs: Sequence[str | os.PathLike[str]], key: str, size: int = 320):
    """(H, W, 3) uint8 bottom view of the simulated grasp ``key`` (see
    :func:`grasplens.learn.pipeline.grasp_key`), re-simulated up to the end of closing."""
    from grasplens.geometry import SE3
    from grasplens.sim.render import render_bottom_view
    from grasplens.sim.trial import close_grasp

    out = _database_of(key, [Path(o) for o in outs])
    obj_name, _, preshape, context, hid = key.split("/")
    config, obj, scene = _replay_scene(str(out.resolve()), obj_name, context)
    hyp = config.make_sampler(scene.pose_world_obj).sample(obj.mesh, config.seed, [int(hid)])
    close_grasp(scene, SE3(tuple(hyp.pos[0]), tuple(hyp.quat[0])), preshape)
    return render_bottom_view(scene, width=size, height=size)


def explain_to_folder(
    model,
    table: pd.DataFrame,
    features: Sequence[str],
    out: str | os.PathLike[str],
    *,
    grasps: Sequence[str] = (),
    all_failures: bool = False,
    limit: int | None = None,
    databases: Sequence[str | os.PathLike[str]] = (),
) -> list[Explanation]:
    """Explain ``grasps`` (ids from ``table``'s index) or every predicted failure; write
    ``out/<n>.json`` and ``out/<n>.png`` per explanation and ``out/explanations.json``.

    table : the grasps' metrics (rows with non-finite features are left out: they cannot be
        explained by those metrics). databases : where simulated grasps come from, for their
        pictures; without them (or for photos) the pictures are left empty.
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
    from grasplens.report.plots import save_png

    records = []
    for n, exp in enumerate(explanations):
        images = {}
        if databases:
            for which, key in (("query", exp.query_id), ("alternative", exp.alternative_id)):
                if _grasp_key_parts(key) is not None:  # photos have no simulation to replay
                    images[which] = grasp_picture(databases, key)
        fig = explanation_figure(
            exp, query_image=images.get("query"), alternative_image=images.get("alternative")
        )
        save_png(fig, folder / f"{n:03d}.png")
        (folder / f"{n:03d}.json").write_text(exp.to_json())
        records.append({"png": f"{n:03d}.png", **json.loads(exp.to_json())})
    (folder / "explanations.json").write_text(json.dumps(records, indent=2))
    return explanations

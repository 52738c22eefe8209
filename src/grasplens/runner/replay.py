"""Replaying one stored grasp: the run's plan, the object, its compiled scene and the hypothesis.

A row of a grasp database is reproducible from the database alone: ``run.json``'s configuration
resolves to the same :class:`~grasplens.runner.plan.RunPlan` (objects, gripper, contexts), the
scene compiles the same way, and hypothesis ``i`` is drawn from ``(seed, i)`` alone by the
run's sampler (:meth:`RunPlan.make_sampler`). :func:`stored_grasp` gathers those for one row,
with the scene from the same per-process cache the batch workers use
(:func:`grasplens.runner.worker.prepare`), so a replayed trial is the stored one, bit for bit
(``grasplens explain`` draws its pictures from it). Not for finding which database holds a
grasp (see :mod:`grasplens.explain.pipeline`) nor for running batches (see
:mod:`grasplens.runner.worker`).
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from grasplens.errors import ConfigError
from grasplens.geometry.se3 import SE3
from grasplens.runner.plan import RunPlan
from grasplens.runner.worker import prepare

if TYPE_CHECKING:
    from grasplens.objects import ObjectModel
    from grasplens.sim.scene import Scene

__all__ = ["StoredGrasp", "run_plan", "stored_grasp"]


@dataclass(frozen=True, eq=False)
class StoredGrasp:
    """What replaying one stored row needs.

    plan : the run's plan, resolved from its ``run.json``.
    object : the object the row was simulated with.
    scene : its compiled scene in the row's context (shared and reused: a trial resets it).
    preshape : the row's preshape.
    hypothesis_id : the row's id.
    pose_obj_tcp : the sampled TCP pose, object frame (metres, wxyz), as the batch drew it.
    """

    plan: RunPlan
    object: ObjectModel
    scene: Scene
    preshape: str
    hypothesis_id: int
    pose_obj_tcp: SE3


@lru_cache(maxsize=8)
def _cached_plan(folder: str, stamp: tuple[int, int]) -> RunPlan:
    from grasplens.runner.config import load_run_config

    return load_run_config(folder).resolve()


def run_plan(out: str | os.PathLike[str]) -> RunPlan:
    """The plan of the run stored in ``out``, resolved once per process (again if its
    ``run.json`` changes).

    Raises
    ------
    DatabaseError
        ``out`` is not a grasplens database.
    ConfigError, MeshError, GripperError
        As :meth:`RunConfig.resolve` (e.g. an object's mesh file is gone).
    """
    folder = Path(out).resolve()
    try:
        info = (folder / "run.json").stat()
        stamp = (info.st_mtime_ns, info.st_size)
    except OSError:
        stamp = (0, 0)  # load_run_config names the missing file
    return _cached_plan(str(folder), stamp)


def stored_grasp(
    out: str | os.PathLike[str], object_name: str, context: str, preshape: str, hypothesis_id: int
) -> StoredGrasp:
    """The plan, object, compiled scene and sampled hypothesis of one row of database ``out``.

    Raises
    ------
    ConfigError
        ``object_name``, ``context`` or ``preshape`` is not in the run (the message lists those
        that are), or ``hypothesis_id`` is negative.
    DatabaseError, MeshError, GripperError
        As :func:`run_plan`.
    """
    plan = run_plan(out)
    if object_name not in plan.object_names:
        raise ConfigError(
            f"object {object_name!r} is not in the run stored in {str(out)!r}; expected one of "
            f"{', '.join(plan.object_names)}"
        )
    if preshape not in plan.preshapes:
        raise ConfigError(
            f"preshape {preshape!r} is not in the run stored in {str(out)!r}; expected one of "
            f"{', '.join(plan.preshapes)}"
        )
    if int(hypothesis_id) < 0:
        raise ConfigError(f"hypothesis id {hypothesis_id!r} is negative; expected an id >= 0")
    index = plan.object_names.index(object_name)
    obj = plan.objects[index]
    scene = prepare(plan, index, plan.context(context).name)
    ids = np.array([int(hypothesis_id)], dtype=np.int64)
    hypothesis = plan.make_sampler(scene.pose_world_obj).sample(obj.surface, plan.config.seed, ids)
    pose = SE3(tuple(hypothesis.pos[0]), tuple(hypothesis.quat[0]))
    return StoredGrasp(plan, obj, scene, preshape, int(hypothesis_id), pose)

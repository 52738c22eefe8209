"""What a worker process (or the main process) does with a batch: compile once, run, return rows.

Backends hand every task the run's :class:`~grasplens.runner.plan.RunPlan` (resolved once in
the main process: objects loaded, gripper built). Compiled scenes are cached per process, keyed
by the plan's key, so a worker that gets many batches compiles each (object, context) once; a
forked worker inherits the scenes the main process compiled. Backends call :func:`execute`; it
never writes to disk.
"""

from __future__ import annotations

from collections import OrderedDict

import numpy as np
import pyarrow as pa

from grasplens.runner.plan import RunPlan
from grasplens.sim.batch import BatchTask, run_batch
from grasplens.sim.scene import Scene

__all__ = ["execute", "prepare"]

_MAX_SCENES = 32  # compiled scenes kept per process (each a few MB)
_scenes: OrderedDict[tuple[str, int, str], Scene] = OrderedDict()


def prepare(plan: RunPlan, object_index: int, context: str) -> Scene:
    """The compiled scene of one object in one context, from this process's cache."""
    key = (plan.key, object_index, context)
    scene = _scenes.get(key)
    if scene is None:
        scene = plan.build_scene(object_index, context)
        _scenes[key] = scene
        while len(_scenes) > _MAX_SCENES:
            _scenes.popitem(last=False)
    else:
        _scenes.move_to_end(key)
    return scene


def execute(plan: RunPlan, task: BatchTask) -> pa.Table:
    """Run one batch; rows as an Arrow table in the database schema."""
    obj = plan.objects[task.object_index]
    scene = prepare(plan, task.object_index, task.context)
    return run_batch(
        scene,
        obj.surface,
        obj.name,
        task.preshape,
        plan.config.seed,
        np.array(task.ids),
        sampler=plan.make_sampler(scene.pose_world_obj),
    )

"""What a worker process (or the main process) does with a batch: compile once, run, return rows.

Compiled scenes and loaded objects are cached per process, keyed by the run configuration, so a
worker that gets many batches compiles each (object, context) once. Backends call
:func:`execute`; it never writes to disk.
"""

from __future__ import annotations

import json
from functools import lru_cache

import numpy as np
import pyarrow as pa

from grasplens.runner.config import RunConfig, load_run_objects
from grasplens.sim.batch import BatchTask, run_batch
from grasplens.sim.scene import Scene, build_scene

__all__ = ["execute", "load_fresh", "prepare"]


@lru_cache(maxsize=8)
def _config(config_json: str) -> RunConfig:
    return RunConfig.from_dict(json.loads(config_json))


@lru_cache(maxsize=4)
def _objects(config_json: str) -> list:
    """The run's objects, loaded once per process."""
    return load_run_objects(_config(config_json))


def load_fresh(config_json: str) -> list:
    """Load the run's objects from their files now and drop what this process had cached.

    The main process calls this at the start of every run, so a mesh edited between two runs in
    one session (a notebook) is never simulated from a stale copy; its in-process and forked
    workers then use these objects.
    """
    _objects.cache_clear()
    _scene.cache_clear()
    return _objects(config_json)


@lru_cache(maxsize=32)
def _scene(config_json: str, object_index: int, context: str) -> Scene:
    config = _config(config_json)
    obj = _objects(config_json)[object_index]
    return build_scene(obj, config.make_gripper(), config.context(context), config.sim)


def prepare(config_json: str, object_index: int, context: str) -> Scene:
    """Load the object and compile its scene in this process's cache (before forking workers)."""
    return _scene(config_json, object_index, context)


def execute(config_json: str, task: BatchTask) -> pa.Table:
    """Run one batch; rows as an Arrow table in the database schema."""
    config = _config(config_json)
    obj = _objects(config_json)[task.object_index]
    scene = _scene(config_json, task.object_index, task.context)
    return run_batch(
        scene,
        obj.mesh,
        obj.name,
        task.preshape,
        config.seed,
        np.array(task.ids),
        sampler=config.make_sampler(scene.pose_world_obj),
    )

"""Running a batch of hypotheses for one (object, gripper, preshape, context) into database rows.

This is the unit of work every backend (in-process, process pool, Ray) executes: it samples the
batch's hypotheses from (seed, id), runs each trial in a scene compiled once per process, and
returns rows in the database schema. It holds no state between calls except the per-process
cache of compiled scenes, which never changes a result.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import pyarrow as pa

from grasplens.sim.prefilter import OverlapFilter
from grasplens.sim.sampler import Hypotheses, NeighbourhoodSampler, SurfaceSampler
from grasplens.sim.scene import Scene
from grasplens.sim.trial import TrialResult, collision_result, run_trial_world, tcp_in_world

__all__ = ["BatchTask", "run_batch", "trial_table"]


@dataclass(frozen=True)
class BatchTask:
    """Which hypotheses to run where. ids : hypothesis ids (any order, no duplicates)."""

    object_index: int
    context: str
    preshape: str
    ids: tuple[int, ...]


def trial_table(
    scene: Scene,
    object_name: str,
    preshape: str,
    seed: int,
    hypotheses: Hypotheses,
    results: list[TrialResult],
) -> pa.Table:
    """The database rows (``grasplens.database.TRIAL_SCHEMA``) of a batch of finished trials.

    Built column by column: one Arrow array per column is much cheaper than one dict per row.
    """
    from grasplens.database.schema import TRIAL_SCHEMA

    n = len(results)

    def each(attr: str) -> list:
        return [getattr(r, attr) for r in results]

    columns = {
        "hypothesis_id": hypotheses.ids,
        "object": [object_name] * n,
        "gripper": [scene.gripper.name] * n,
        "preshape": [preshape] * n,
        "context": [scene.context.name] * n,
        "outcome": each("outcome"),
        "reason": each("reason"),
        "pos_x": hypotheses.pos[:, 0],
        "pos_y": hypotheses.pos[:, 1],
        "pos_z": hypotheses.pos[:, 2],
        "quat_w": hypotheses.quat[:, 0],
        "quat_x": hypotheses.quat[:, 1],
        "quat_y": hypotheses.quat[:, 2],
        "quat_z": hypotheses.quat[:, 3],
        "offset_d": hypotheses.offset,
        "surface_x": hypotheses.surface[:, 0],
        "surface_y": hypotheses.surface[:, 1],
        "surface_z": hypotheses.surface[:, 2],
        "n_contacts": [len(r.contact_force) for r in results],
        "finger_opening_cmd": each("finger_opening_cmd"),
        "finger_opening": each("finger_opening"),
        "disp_close": each("disp_close"),
        "disp_lift": each("disp_lift"),
        "q1": each("q1"),
        "q2": each("q2"),
        "q3": each("q3"),
        "sim_time": each("sim_time"),
        "wall_time": each("wall_time"),
        "steps": each("steps"),
        "seed": [int(seed)] * n,
        "parent_id": hypotheses.parent_ids if hypotheses.parent_ids is not None else [None] * n,
    }
    arrays = {
        name: pa.array(values, type=TRIAL_SCHEMA.field(name).type)
        for name, values in columns.items()
    }
    arrays.update(_contact_arrays(results))
    # Every column is built with its schema type, so the table is in the schema as it stands;
    # the database writer still validates what it is given.
    return pa.Table.from_arrays([arrays[name] for name in TRIAL_SCHEMA.names], schema=TRIAL_SCHEMA)


def _contact_arrays(results: list[TrialResult]) -> dict[str, pa.Array]:
    """The per-trial contact lists as Arrow list arrays, from one concatenation per column."""
    counts = np.array([len(r.contact_force) for r in results], dtype=np.int32)
    offsets = pa.array(np.concatenate([[0], np.cumsum(counts)]).astype(np.int32))

    def nested(attr: str, width: int | None, dtype) -> pa.Array:
        parts = [getattr(r, attr) for r in results]
        flat = np.concatenate(parts).astype(dtype) if parts else np.zeros(0, dtype)
        values = pa.array(flat.reshape(-1))
        if width is not None:
            values = pa.FixedSizeListArray.from_arrays(values, width)
        return pa.ListArray.from_arrays(offsets, values)

    return {
        "contact_pos": nested("contact_pos", 3, np.float64),
        "contact_normal": nested("contact_normal", 3, np.float64),
        "contact_force": nested("contact_force", None, np.float64),
        "contact_finger": nested("contact_finger", None, np.int16),
    }


def run_batch(
    scene: Scene,
    mesh,
    object_name: str,
    preshape: str,
    seed: int,
    ids: np.ndarray,
    sampler: SurfaceSampler | NeighbourhoodSampler | None = None,
    prefilter: bool = True,
) -> pa.Table:
    """Sample and simulate hypotheses ``ids`` in ``scene``; rows in the database schema.

    prefilter : reject the hypotheses whose open gripper surely overlaps the object in one
        vectorised test (:class:`grasplens.sim.prefilter.OverlapFilter`) before MuJoCo's own
        check. It gives the same rows (except ``wall_time``), only faster; False is for tests.
    """
    hypotheses = (sampler or SurfaceSampler()).sample(mesh, seed, np.asarray(ids, dtype=np.int64))
    pos_world, quat_world = tcp_in_world(scene, hypotheses.pos, hypotheses.quat)
    sure = np.zeros(len(hypotheses), dtype=bool)
    rejected = None  # the result of every flagged hypothesis: one object, shared by their rows
    if prefilter and len(hypotheses):
        start = time.perf_counter()
        sure = _overlap_filter(scene, preshape).sure_object_overlap(pos_world, quat_world)
        rejected = collision_result("object_collision")
        rejected.wall_time = (time.perf_counter() - start) / len(hypotheses)
    results = [
        rejected if flagged else run_trial_world(scene, pos, quat, preshape)
        for flagged, pos, quat in zip(sure.tolist(), pos_world, quat_world, strict=True)
    ]
    return trial_table(scene, object_name, preshape, seed, hypotheses, results)


def _overlap_filter(scene: Scene, preshape: str) -> OverlapFilter:
    """The scene's overlap pre-filter for one preshape, built once."""
    key = ("overlap_filter", preshape)
    if key not in scene.extra:
        scene.extra[key] = OverlapFilter.from_scene(scene, preshape)
    return scene.extra[key]

"""Running a batch of hypotheses for one (object, gripper, preshape, context) into database rows.

This is the unit of work every backend (in-process, process pool, Ray) executes: it samples the
batch's hypotheses from (seed, id), runs each trial in a scene compiled once per process, and
returns rows in the database schema. It holds no state between calls except the per-process
cache of compiled scenes, which never changes a result.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from operator import attrgetter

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
    Rows that share one result object (every pre-filtered rejection of a batch does) are read
    once: a column is built from the distinct results and then taken row by row.
    """
    from grasplens.database.schema import TRIAL_SCHEMA

    n = len(results)
    # Distinct results by identity, in order of first occurrence, and each row's index among
    # them (loops in C: a batch has thousands of rows).
    ids = list(map(id, results))
    first = dict(zip(ids, results, strict=True))
    distinct = list(first.values())
    slot = {key: j for j, key in enumerate(first)}
    rows = np.array(list(map(slot.__getitem__, ids)), dtype=np.int64)
    take = pa.array(rows)

    def each(name: str, values) -> pa.Array:
        return pa.array(values, type=TRIAL_SCHEMA.field(name).type).take(take)

    def constant(name: str, value) -> pa.Array:
        # pa.repeat fills the array in C: converting a list of n equal values costs far more.
        return pa.repeat(pa.scalar(value, type=TRIAL_SCHEMA.field(name).type), n)

    counts = np.array([len(r.contact_force) for r in distinct], dtype=np.int32)
    arrays = {
        "hypothesis_id": pa.array(hypotheses.ids, type=pa.int64()),
        "object": constant("object", object_name),
        "gripper": constant("gripper", scene.gripper.name),
        "preshape": constant("preshape", preshape),
        "context": constant("context", scene.context.name),
        "seed": constant("seed", int(seed)),
        "parent_id": pa.array(hypotheses.parent_ids, type=pa.int64())
        if hypotheses.parent_ids is not None
        else pa.nulls(n, type=pa.int64()),
        "n_contacts": each("n_contacts", counts),
        **{
            name: pa.array(values, type=pa.float64())
            for name, values in (
                ("pos_x", hypotheses.pos[:, 0]),
                ("pos_y", hypotheses.pos[:, 1]),
                ("pos_z", hypotheses.pos[:, 2]),
                ("quat_w", hypotheses.quat[:, 0]),
                ("quat_x", hypotheses.quat[:, 1]),
                ("quat_y", hypotheses.quat[:, 2]),
                ("quat_z", hypotheses.quat[:, 3]),
                ("offset_d", hypotheses.offset),
                ("surface_x", hypotheses.surface[:, 0]),
                ("surface_y", hypotheses.surface[:, 1]),
                ("surface_z", hypotheses.surface[:, 2]),
            )
        },
        **{
            name: each(name, values)
            for name, values in zip(_RESULT_COLUMNS, _result_columns(distinct), strict=True)
        },
    }
    # Contact lists, in row order: only rows with contacts add values.
    row_counts = counts[rows]
    offsets = pa.array(np.concatenate([[0], np.cumsum(row_counts)]).astype(np.int32))
    holders = [distinct[j] for j in rows[row_counts > 0]]
    for name, width, dtype in (
        ("contact_pos", 3, np.float64),
        ("contact_normal", 3, np.float64),
        ("contact_force", None, np.float64),
        ("contact_finger", None, np.int16),
    ):
        parts = [getattr(r, name) for r in holders]
        flat = np.concatenate(parts).astype(dtype).reshape(-1) if parts else np.zeros(0, dtype)
        values = pa.array(flat, type=pa.from_numpy_dtype(dtype))  # no type inference pass
        if width is not None:
            values = pa.FixedSizeListArray.from_arrays(values, width)
        arrays[name] = pa.ListArray.from_arrays(offsets, values)
    # Every column is built with its schema type, so the table is in the schema as it stands;
    # the database writer still validates what it is given.
    return pa.Table.from_arrays([arrays[name] for name in TRIAL_SCHEMA.names], schema=TRIAL_SCHEMA)


# The columns that are one attribute of a TrialResult each, by the same name.
_RESULT_COLUMNS = (
    "outcome",
    "reason",
    "finger_opening_cmd",
    "finger_opening",
    "disp_close",
    "disp_lift",
    "q1",
    "q2",
    "q3",
    "sim_time",
    "wall_time",
    "steps",
)
_read_result = attrgetter(*_RESULT_COLUMNS)


def _result_columns(results: list[TrialResult]) -> list[tuple]:
    """The values of each of _RESULT_COLUMNS, one tuple per column, in ``results`` order (one
    pass over the results, transposed in C)."""
    if not results:
        return [()] * len(_RESULT_COLUMNS)
    return list(zip(*map(_read_result, results), strict=True))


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

"""Running a batch of hypotheses for one (object, gripper, preshape, context) into database rows.

This is the unit of work every backend (in-process, process pool, Ray) executes: it samples the
batch's hypotheses from (seed, id), runs each trial in a scene compiled once per process, and
returns rows in the database schema. It holds no state between calls except the per-process
cache of compiled scenes, which never changes a result.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass
from operator import attrgetter
from typing import TYPE_CHECKING, Any

import numpy as np
import pyarrow as pa

from grasplens.database import arrow
from grasplens.database.schema import (
    TRIAL_COLUMNS,
    TRIAL_SCHEMA,
    Column,
    Origin,
    names_of,
    schema_of,
)
from grasplens.sim.prefilter import OverlapFilter
from grasplens.sim.sampler import Hypotheses, Sampler, SurfaceSampler
from grasplens.sim.scene import Scene
from grasplens.sim.scene_cache import OverlapTest
from grasplens.sim.trial import TrialResult, collision_result, run_trial_world, tcp_in_world

if TYPE_CHECKING:
    import trimesh

    from grasplens.objects.surface import SurfaceMesh

__all__ = ["BatchTask", "Screened", "run_batch", "screen", "trial_table"]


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
    *,
    columns: Sequence[Column] = TRIAL_COLUMNS,
) -> pa.Table:
    """The database rows (``grasplens.database.TRIAL_SCHEMA``) of a batch of finished trials.

    Every column comes from where ``columns`` says (:class:`grasplens.database.schema.Origin`):
    the task, the hypotheses, or the attribute of the same name of each result. ``columns`` is
    the stored table (:data:`~grasplens.database.schema.TRIAL_COLUMNS`) unless a test extends it.

    Built column by column: one Arrow array per column is much cheaper than one dict per row.
    Rows that share one result object (every pre-filtered rejection of a batch does) are read
    once: a column is built from the distinct results and then taken row by row.
    """
    schema = TRIAL_SCHEMA if columns is TRIAL_COLUMNS else schema_of(columns)
    n = len(results)
    # Distinct results by identity, in order of first occurrence, and each row's index among
    # them (loops in C: a batch has thousands of rows).
    ids = list(map(id, results))
    first = dict(zip(ids, results, strict=True))
    distinct = list(first.values())
    slot = {key: j for j, key in enumerate(first)}
    rows = np.array(list(map(slot.__getitem__, ids)), dtype=np.int64)
    # Arrays are built from buffers (grasplens.database.arrow): pa.array would load pandas.
    take = arrow.numbers(rows, pa.int64())
    task: dict[str, str | int] = {
        "object": object_name,
        "gripper": scene.gripper.name,
        "preshape": preshape,
        "context": scene.context.name,
        "seed": int(seed),
    }

    arrays: dict[str, pa.Array] = {}
    for column in columns:
        if column.origin is Origin.TASK:
            # pa.repeat fills the array in C: converting a list of n equal values costs more.
            arrays[column.name] = pa.repeat(arrow.scalar(task[column.name], column.type), n)
        elif column.origin is Origin.HYPOTHESIS:
            arrays[column.name] = _hypothesis_column(hypotheses, column)
    result_names = names_of(Origin.RESULT, columns)
    for name, values in zip(result_names, _result_columns(distinct, result_names), strict=True):
        arrays[name] = arrow.array(values, schema.field(name).type).take(take)
    # Contact lists, in row order: only rows with contacts add values.
    counts = np.array([len(r.contact_force) for r in distinct], dtype=np.int32)
    row_counts = counts[rows]
    offsets = arrow.numbers(np.concatenate([[0], np.cumsum(row_counts)]), pa.int32())
    holders = [distinct[j] for j in rows[row_counts > 0]]
    for column in columns:
        if column.origin is Origin.CONTACTS:
            arrays[column.name] = _contact_column(holders, column, offsets)
    # Every column is built with its schema type, so the table is in the schema as it stands;
    # the database writer still validates what it is given.
    return pa.Table.from_arrays([arrays[name] for name in schema.names], schema=schema)


def _hypothesis_column(hypotheses: Hypotheses, column: Column) -> pa.Array:
    """The column that ``column.source`` names: (array of Hypotheses, column or None)."""
    assert column.source is not None, f"column {column.name!r} names no source"
    attribute, index = column.source
    values = getattr(hypotheses, attribute)
    if values is None:  # e.g. parent_ids outside a neighbourhood run
        return pa.nulls(len(hypotheses), type=column.type)
    return arrow.array(values if index is None else values[:, index], column.type)


def _contact_column(holders: list[TrialResult], column: Column, offsets: pa.Array) -> pa.Array:
    """A per-contact list column: the attribute ``column.name`` of each result with contacts,
    in row order, cut at ``offsets`` ((rows + 1,) int32)."""
    item = column.type.value_type  # a list's item: a number, or a fixed-size list of them
    width = item.list_size if pa.types.is_fixed_size_list(item) else None
    leaf = item.value_type if width is not None else item
    dtype = arrow.numpy_type(leaf)
    parts = [getattr(r, column.name) for r in holders]
    flat = np.concatenate(parts).astype(dtype).reshape(-1) if parts else np.zeros(0, dtype)
    values = arrow.numbers(flat, leaf)  # no type inference pass
    if width is not None:
        values = pa.FixedSizeListArray.from_arrays(values, width)
    return pa.ListArray.from_arrays(offsets, values)


def _result_columns(results: list[TrialResult], names: tuple[str, ...]) -> list[tuple[Any, ...]]:
    """The values of the attributes ``names`` of ``results``, one tuple per name, in
    ``results`` order (one pass over the results, transposed in C)."""
    if not results:
        return [()] * len(names)
    read = attrgetter(*names)
    if len(names) == 1:  # attrgetter of one name gives the value, not a 1-tuple
        return [tuple(map(read, results))]
    return list(zip(*map(read, results), strict=True))


@dataclass(frozen=True)
class Screened:
    """A batch's hypotheses, in the world, and those the pre-filter rejected.

    pos_world, quat_world : (B, 3) m and (B, 4) wxyz TCP poses. results : (B,) the collision
    result of each rejected hypothesis (one object per kind, shared by their rows), None for
    those left to simulate.
    """

    hypotheses: Hypotheses
    pos_world: np.ndarray
    quat_world: np.ndarray
    results: list[TrialResult | None]


def screen(
    scene: Scene,
    mesh: SurfaceMesh | trimesh.Trimesh,
    preshape: str,
    seed: int,
    ids: np.ndarray,
    sampler: Sampler | None = None,
    *,
    prefilter: bool = True,
) -> Screened:
    """Sample hypotheses ``ids`` and reject, in one vectorised test, those whose open gripper
    surely overlaps the object or surely collides with the context's environment only
    (:class:`grasplens.sim.prefilter.OverlapFilter`; none if not ``prefilter``): what every
    engine does before MuJoCo's own check of the rest."""
    hypotheses = (sampler or SurfaceSampler()).sample(mesh, seed, np.asarray(ids, dtype=np.int64))
    pos_world, quat_world = tcp_in_world(scene, hypotheses.pos, hypotheses.quat)
    results: list[TrialResult | None] = [None] * len(hypotheses)
    if prefilter and len(hypotheses):
        start = time.perf_counter()
        overlap = _overlap_filter(scene, preshape)
        on_object = overlap.sure_object_overlap(pos_world, quat_world)
        on_environment = overlap.sure_environment_collision(pos_world, quat_world)
        per_hypothesis = (time.perf_counter() - start) / len(hypotheses)
        for outcome, flagged in (
            ("collision", on_environment & ~on_object),
            ("object_collision", on_object),
        ):
            result = collision_result(outcome)
            result.wall_time = per_hypothesis
            for i in np.flatnonzero(flagged).tolist():
                results[i] = result
    return Screened(hypotheses, pos_world, quat_world, results)


def run_batch(
    scene: Scene,
    mesh: SurfaceMesh | trimesh.Trimesh,
    object_name: str,
    preshape: str,
    seed: int,
    ids: np.ndarray,
    sampler: Sampler | None = None,
    *,
    prefilter: bool = True,
) -> pa.Table:
    """Sample and simulate hypotheses ``ids`` in ``scene``; rows in the database schema.

    prefilter : reject the hypotheses that surely collide first (:func:`screen`). It gives the
        same rows (except ``wall_time``), only faster; False is for tests.
    """
    screened = screen(scene, mesh, preshape, seed, ids, sampler, prefilter=prefilter)
    results = [
        run_trial_world(scene, pos, quat, preshape) if rejected is None else rejected
        for rejected, pos, quat in zip(
            screened.results, screened.pos_world, screened.quat_world, strict=True
        )
    ]
    return trial_table(scene, object_name, preshape, seed, screened.hypotheses, results)


def _overlap_filter(scene: Scene, preshape: str) -> OverlapTest:
    """The scene's overlap pre-filter for one preshape, built once."""
    filters = scene.cache.overlap_filters
    if preshape not in filters:
        filters[preshape] = OverlapFilter.from_scene(scene, preshape)
    return filters[preshape]

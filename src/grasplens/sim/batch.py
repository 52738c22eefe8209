"""Running a batch of hypotheses for one (object, gripper, preshape, context) into database rows.

This is the unit of work every backend (in-process, process pool, Ray) executes: it samples the
batch's hypotheses from (seed, id), runs each trial in a scene compiled once per process, and
returns rows in the database schema. It holds no state between calls except the per-process
cache of compiled scenes, which never changes a result.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from grasplens.geometry.se3 import SE3
from grasplens.sim.sampler import SurfaceSampler
from grasplens.sim.scene import Scene
from grasplens.sim.trial import TrialResult, run_trial

__all__ = ["BatchTask", "trial_rows", "run_batch"]


@dataclass(frozen=True)
class BatchTask:
    """Which hypotheses to run where. ids : hypothesis ids (any order, no duplicates)."""

    object_index: int
    context: str
    preshape: str
    ids: tuple[int, ...]


def trial_rows(
    scene: Scene,
    object_name: str,
    preshape: str,
    seed: int,
    hypotheses,
    results: list[TrialResult],
) -> list[dict]:
    """Database rows (see ``grasplens.database.schema``) of a batch of finished trials."""
    rows = []
    for k, res in enumerate(results):
        rows.append(
            {
                "hypothesis_id": int(hypotheses.ids[k]),
                "object": object_name,
                "gripper": scene.gripper.name,
                "preshape": preshape,
                "context": scene.context.name,
                "outcome": res.outcome,
                "reason": res.reason,
                "pos_x": float(hypotheses.pos[k, 0]),
                "pos_y": float(hypotheses.pos[k, 1]),
                "pos_z": float(hypotheses.pos[k, 2]),
                "quat_w": float(hypotheses.quat[k, 0]),
                "quat_x": float(hypotheses.quat[k, 1]),
                "quat_y": float(hypotheses.quat[k, 2]),
                "quat_z": float(hypotheses.quat[k, 3]),
                "offset_d": float(hypotheses.offset[k]),
                "surface_x": float(hypotheses.surface[k, 0]),
                "surface_y": float(hypotheses.surface[k, 1]),
                "surface_z": float(hypotheses.surface[k, 2]),
                "contact_pos": res.contact_pos.tolist(),
                "contact_normal": res.contact_normal.tolist(),
                "contact_force": res.contact_force.tolist(),
                "contact_finger": res.contact_finger.tolist(),
                "n_contacts": len(res.contact_force),
                "finger_opening_cmd": res.finger_opening_cmd,
                "finger_opening": res.finger_opening,
                "disp_close": res.disp_close,
                "disp_lift": res.disp_lift,
                "sim_time": res.sim_time,
                "wall_time": res.wall_time,
                "steps": res.steps,
                "seed": int(seed),
            }
        )
    return rows


def run_batch(
    scene: Scene,
    mesh,
    object_name: str,
    preshape: str,
    seed: int,
    ids: np.ndarray,
    sampler: SurfaceSampler | None = None,
) -> list[dict]:
    """Sample and simulate hypotheses ``ids`` in ``scene``; rows in the database schema."""
    hypotheses = (sampler or SurfaceSampler()).sample(mesh, seed, np.asarray(ids, dtype=np.int64))
    results = [
        run_trial(scene, SE3(tuple(hypotheses.pos[k]), tuple(hypotheses.quat[k])), preshape)
        for k in range(len(hypotheses))
    ]
    return trial_rows(scene, object_name, preshape, seed, hypotheses, results)

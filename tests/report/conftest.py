"""A small hand-made grasp database whose success rates are known by hand.

Contexts and outcomes (ids 0..9 in each):

- ``free_float``: 0-5 success, 6 failure_missed, 7 failure_dropped, 8 collision, 9 sim_failure
  → 6 successes / 9 simulated / 10 → 66.7 % without, 60.0 % with collisions.
- ``table:0``: 0 and 2 success, 1 collision, 3 object_collision, the rest failure_missed
  → 2 / 8 / 10 → 25.0 % / 20.0 %.
- ``table:1``: all failure_dropped → 0 / 10 / 10 → 0.0 % / 0.0 % (an empty Fig. 7 panel).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest

from grasplens.database import open_run, write_batch

CONTEXTS = ("free_float", "table:0", "table:1")
OUTCOMES_BY_CONTEXT = {
    "free_float": ["success"] * 6
    + ["failure_missed", "failure_dropped", "collision", "sim_failure"],
    "table:0": ["success", "collision", "success", "object_collision"] + ["failure_missed"] * 6,
    "table:1": ["failure_dropped"] * 10,
}
#: context → (n_success, n_simulated, n)
COUNTS = {"free_float": (6, 9, 10), "table:0": (2, 8, 10), "table:1": (0, 10, 10)}
OBJECT_SPEC = "box:0.1x0.08x0.06"
OBJECT = "box"
GRIPPER = "parallel_jaw"
PRESHAPE = "default"


def make_rows(obj: str = OBJECT, preshape: str = PRESHAPE) -> list[dict[str, Any]]:
    rows = []
    for context, outcomes in OUTCOMES_BY_CONTEXT.items():
        for hid, outcome in enumerate(outcomes):
            # The same hypothesis has the same pose in every context (seed 001 section 6).
            rng = np.random.default_rng(hid)
            pos = rng.uniform(-0.08, 0.08, size=3)
            quat = rng.normal(size=4)
            quat /= np.linalg.norm(quat)
            rows.append(
                {
                    "hypothesis_id": hid,
                    "object": obj,
                    "gripper": GRIPPER,
                    "preshape": preshape,
                    "context": context,
                    "outcome": outcome,
                    "pos_x": float(pos[0]),
                    "pos_y": float(pos[1]),
                    "pos_z": float(pos[2]),
                    "quat_w": float(quat[0]),
                    "quat_x": float(quat[1]),
                    "quat_y": float(quat[2]),
                    "quat_z": float(quat[3]),
                    "surface_x": 0.05,
                    "surface_y": 0.0,
                    "surface_z": 0.0,
                }
            )
    return rows


def make_database(
    out: Path, obj: str = OBJECT, spec: str = OBJECT_SPEC, preshapes: tuple[str, ...] = (PRESHAPE,)
) -> Path:
    config = {
        "objects": [spec],
        "contexts": list(CONTEXTS),
        "hypotheses": 10,
        "seed": 3,
        "gripper": GRIPPER,
        "preshapes": list(preshapes),
    }
    open_run(out, config)
    for preshape in preshapes:
        write_batch(out, make_rows(obj, preshape))
    return out


@pytest.fixture(scope="module")
def database(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return make_database(tmp_path_factory.mktemp("db") / "box_run")

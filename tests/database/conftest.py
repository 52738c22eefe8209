"""Shared trial rows for the database tests."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from grasplens.database import OUTCOMES


def make_row(hypothesis_id: int, context: str = "table:0", **overrides: Any) -> dict[str, Any]:
    """A complete trial row whose values are all derived from its id (so they can be checked)."""
    rng = np.random.default_rng(hypothesis_id)
    n = hypothesis_id % 4
    normals = rng.normal(size=(n, 3))
    normals /= np.maximum(np.linalg.norm(normals, axis=1, keepdims=True), 1e-12)
    quat = rng.normal(size=4)
    quat /= np.linalg.norm(quat)
    outcome = OUTCOMES[hypothesis_id % len(OUTCOMES)]
    row = {
        "hypothesis_id": hypothesis_id,
        "object": "mug",
        "gripper": "pg70",
        "preshape": "default",
        "context": context,
        "outcome": outcome,
        "reason": "mujoco warning: nan in qacc" if outcome == "sim_failure" else None,
        "pos_x": float(rng.normal()),
        "pos_y": float(rng.normal()),
        "pos_z": float(rng.normal()),
        "quat_w": float(quat[0]),
        "quat_x": float(quat[1]),
        "quat_y": float(quat[2]),
        "quat_z": float(quat[3]),
        "offset_d": 0.01 * hypothesis_id,
        "surface_x": 0.1,
        "surface_y": -0.2,
        "surface_z": 0.3,
        "contact_pos": rng.normal(size=(n, 3)),
        "contact_normal": normals,
        "contact_force": rng.uniform(0, 10, size=n),
        "contact_finger": np.arange(n, dtype=np.int16) % 2,
        "n_contacts": n,
        "finger_opening_cmd": 0.08,
        "finger_opening": 0.05,
        "disp_close": 0.001,
        "disp_lift": 0.002,
        "sim_time": 1.5,
        "wall_time": 0.02,
        "seed": 1000 + hypothesis_id,
    }
    row.update(overrides)
    return row


@pytest.fixture
def config() -> dict[str, Any]:
    return {"seed": 7, "contexts": ["free_float", "table:0"], "gripper": {"name": "pg70"}}


@pytest.fixture(name="make_row")
def make_row_fixture() -> Any:
    return make_row

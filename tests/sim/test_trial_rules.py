"""The rules that decide an outcome where the physics alone would mislead (README, "What a
trial does"): fingers that pass through an object never hold it."""

from __future__ import annotations

import numpy as np
import pytest

from grasplens.grippers import PG70
from grasplens.objects import load_object
from grasplens.sim import SimOptions, build_scene, parse_context, run_batch
from grasplens.sim.trial import SUNK_SHARE_LIMIT


def _rows(obj, gripper, preshape: str, context: str, n: int, seed: int = 0):
    scene = build_scene(obj, gripper, parse_context(context), SimOptions())
    return run_batch(scene, obj.mesh, obj.name, preshape, seed, np.arange(n)).to_pandas()


@pytest.fixture(scope="module")
def small_sphere_rows():
    # 8 mm across and 0.13 g: the jaw's 2 x 80 N squeeze sinks both pads to its centre.
    return _rows(load_object("sphere:0.004"), PG70, "c0", "free_float", 150)


def test_pads_that_meet_inside_a_small_sphere_never_hold_it(small_sphere_rows):
    rows = small_sphere_rows
    assert "success" not in set(rows["outcome"])
    sank = rows[rows["reason"].fillna("").str.startswith("two fingers sank")]
    assert len(sank) > 20  # the sphere is touched, so there are such trials
    assert set(sank["outcome"]) == {"sim_failure"}
    assert sank["reason"].str.contains("mm of the object between them").all()


def test_no_stored_opening_is_past_the_closed_jaw(small_sphere_rows):
    simulated = small_sphere_rows["finger_opening"].dropna()
    assert len(simulated) > 20
    assert simulated.min() >= -0.0005  # the pads stop where they touch, within 0.5 mm


def test_a_heavy_object_squeezed_by_the_jaw_is_not_taken_for_a_pass_through():
    rows = _rows(load_object("mug"), PG70, "c0", "free_float", 600)
    assert (rows["outcome"] == "success").sum() > 5
    assert not rows["reason"].fillna("").str.startswith("two fingers sank").any()
    assert 0.5 < SUNK_SHARE_LIMIT < 1.0

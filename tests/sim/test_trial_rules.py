"""The rules that decide an outcome where the physics alone would mislead (README, "What a
trial does"): fingers that pass through an object never hold it; a hold without a squeeze is
``caged``, not ``success``; where the mesh lies in its file does not matter."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from grasplens.grippers import PG70, SDH2
from grasplens.objects import load_object
from grasplens.sim import SimOptions, build_scene, parse_context, run_batch
from grasplens.sim.grip import grip_squeeze, is_grip, squeeze
from grasplens.sim.scene import free_joint_qpos
from grasplens.sim.trial import SUNK_SHARE_LIMIT


def _rows(obj, gripper, preshape: str, context: str, n, seed: int = 0):
    """Rows of hypotheses ``range(n)`` (or the ids in ``n``) of seed ``seed``."""
    scene = build_scene(obj, gripper, parse_context(context), SimOptions())
    ids = np.arange(n) if isinstance(n, int) else np.asarray(n)
    return run_batch(scene, obj.mesh, obj.name, preshape, seed, ids).to_pandas()


@pytest.fixture(scope="module")
def mug():
    return load_object("mug")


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


# Hypotheses of seed 0 that the SDH holds through the lift without squeezing the mug: the
# fingers hook its rim or handle, or enclose it (squeeze after closing 0.0-0.4 N).
HOOKED = {("cparsmall", "table:0"): [15326], ("cparsmall", "free_float"): [12746, 21125]}


@pytest.mark.parametrize(("preshape", "context"), list(HOOKED))
def test_a_mug_held_without_a_squeeze_is_caged_not_a_success(mug, preshape, context):
    rows = _rows(mug, SDH2, preshape, context, HOOKED[preshape, context])
    assert list(rows["outcome"]) == ["caged"] * len(rows)
    assert rows["reason"].str.contains("hooked, wedged or caged").all()
    for _, row in rows.iterrows():
        pressed = squeeze(np.stack(row.contact_normal), row.contact_force, row.contact_finger)
        assert pressed < grip_squeeze(mug.mass, SimOptions().friction)


def test_every_stored_success_is_a_grip_and_every_caged_hold_is_not(mug):
    rows = _rows(mug, SDH2, "cpar", "table:0", 1500)
    held = rows[rows["outcome"].isin(["success", "caged"])]
    assert (held["outcome"] == "success").sum() > 10
    friction = SimOptions().friction
    for _, row in held.iterrows():
        grip = is_grip(
            np.stack(row.contact_normal), row.contact_force, row.contact_finger, mug.mass, friction
        )
        assert grip == (row.outcome == "success"), row.hypothesis_id


# Outcomes of one hypothesis may differ between the cube and the translated cube only through
# rounding in world coordinates: at most this share of the trials (seen: 0-2 of 1,000).
TRANSLATION_TOLERANCE = 0.01


@pytest.fixture(scope="module")
def cubes(tmp_path_factory):
    """The same 5 cm cube, as OBJ files: at the origin, at (0.5, 0.3, 0.2) m and 5 m away."""
    folder = tmp_path_factory.mktemp("cubes")
    out = {}
    for name, shift in {"origin": (0, 0, 0), "near": (0.5, 0.3, 0.2), "far": (5.0, 0, 0)}.items():
        mesh = trimesh.creation.box(extents=(0.05, 0.05, 0.05))
        mesh.apply_translation(shift)
        mesh.export(folder / f"cube_{name}.obj")
        out[name] = load_object(str(folder / f"cube_{name}.obj"))
    return out


@pytest.mark.parametrize("context", ["free_float", "table:0"])
@pytest.mark.parametrize("moved", ["near", "far"])
def test_moving_the_mesh_in_its_file_does_not_change_the_outcomes(cubes, context, moved):
    n = 600
    at_origin = _rows(cubes["origin"], PG70, "c0", context, n)
    elsewhere = _rows(cubes[moved], PG70, "c0", context, n)
    simulated = ~at_origin["outcome"].isin(["collision", "object_collision"])
    assert simulated.sum() > 20 and (at_origin["outcome"] == "success").sum() > 0
    changed = (at_origin["outcome"] != elsewhere["outcome"]).sum()
    assert changed <= TRANSLATION_TOLERANCE * n
    if context == "free_float":  # the same world, exactly: nothing may change
        assert changed == 0
        np.testing.assert_allclose(elsewhere["disp_lift"], at_origin["disp_lift"], atol=1e-6)


def test_the_object_body_sits_at_the_centre_of_mass(mug):
    for context in ("free_float", "table:0"):
        scene = build_scene(mug, PG70, parse_context(context))
        assert scene.model.body_ipos[scene.object_body] == pytest.approx([0.0, 0.0, 0.0])
        qpos = free_joint_qpos(scene.com_obj, scene.pose_world_obj)
        # Every context puts the centre of mass above the world origin (free float: at it).
        np.testing.assert_allclose(qpos[:2], 0.0, atol=1e-12)
        np.testing.assert_allclose(qpos[:3], scene.pose_world_obj.apply(mug.com[None])[0])

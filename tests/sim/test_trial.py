"""Physical behaviour of one grasp trial: what a user relies on when trusting an outcome."""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np
import pandas as pd
import pyarrow as pa
import pytest

from grasplens.database.schema import TRIAL_COLUMNS, Column, Origin, names_of, schema_of
from grasplens.geometry import SE3
from grasplens.grippers import PG70
from grasplens.objects import load_object
from grasplens.runner.config import load_run_objects
from grasplens.sim import (
    SimOptions,
    SurfaceSampler,
    TrialResult,
    build_scene,
    close_grasp,
    parse_context,
    run_batch,
    run_trial,
)
from grasplens.sim.batch import trial_table
from grasplens.sim.scene import free_joint_qpos
from grasplens.sim.trial import minimum_jerk, run_trial_world, tcp_in_world

STANDING = "table:4"  # the box standing on its 5 x 15 cm face: 5 cm across, 20 cm tall


@pytest.fixture(scope="module")
def box():
    return load_object("box")


def _scene(obj, context="free_float", friction=0.8, **gripper):
    g = dataclasses.replace(PG70, **gripper) if gripper else PG70
    return build_scene(obj, g, parse_context(context), SimOptions(friction=friction))


def test_minimum_jerk_profile_values():
    np.testing.assert_allclose(minimum_jerk(np.array([0.0, 0.5, 1.0])), [0.0, 0.5, 1.0])
    # 10 s^3 - 15 s^4 + 6 s^5 at s = 0.25, by hand: 0.15625 - 0.05859375 + 0.005859375
    np.testing.assert_allclose(minimum_jerk(0.25), 0.103515625, rtol=1e-12)
    assert minimum_jerk(-1.0) == 0.0 and minimum_jerk(2.0) == 1.0


def test_top_grasp_of_standing_box_lifts_it(box, top_grasp):
    scene = _scene(box, STANDING)
    result = run_trial(scene, top_grasp(scene, box), "c0")
    assert result.outcome == "success", result.reason
    assert set(result.contact_finger.tolist()) == {0, 1}
    # The squeeze is the configured per-pad force, shared by the contact points of each pad.
    for finger in (0, 1):
        total = result.contact_force[result.contact_finger == finger].sum()
        np.testing.assert_allclose(total, PG70.grip_force, rtol=0.1)
    # The pads stop on the 5 cm faces (soft contacts sink well under a millimetre).
    np.testing.assert_allclose(result.finger_opening, 0.05, atol=1e-3)
    assert result.finger_opening_cmd == pytest.approx(0.0)
    # Normals point from the finger into the object: towards the box's centre plane.
    inward = -np.sign(result.contact_pos[:, 0])
    assert np.all(result.contact_normal[:, 0] * inward > 0.9)
    assert result.disp_lift < scene.options.drop_tolerance
    assert result.sim_time > scene.options.lift_time
    # The gripper went up 10 cm and took the box with it.
    d = scene.data
    np.testing.assert_allclose(d.qpos[scene.lift_qpos], scene.context.lift_height, atol=1e-3)
    box_z = d.qpos[scene.object_qpos + 2]
    np.testing.assert_allclose(box_z - scene.pose_world_obj.pos[2], 0.10, atol=3e-3)


def test_without_friction_a_box_on_the_table_is_never_lifted(box, top_grasp):
    scene = _scene(box, STANDING, friction=0.0)
    result = run_trial(scene, top_grasp(scene, box), "c0")
    assert result.outcome == "failure_dropped"
    assert result.disp_lift > scene.options.drop_tolerance


def test_friction_given_is_the_friction_in_the_contacts(box, top_grasp):
    import mujoco

    scene = _scene(box, STANDING, friction=0.37)
    result = run_trial(scene, top_grasp(scene, box), "c0")
    assert result.outcome == "success"
    m, d = scene.model, scene.data
    pad_contacts = [i for i in range(d.ncon) if (scene.geom_finger[d.contact.geom[i]] >= 0).any()]
    assert pad_contacts
    np.testing.assert_allclose(d.contact.friction[pad_contacts, 0], 0.37)
    # Object resting on the table: the contact uses the table friction, not the larger one.
    table_scene = build_scene(
        box, PG70, parse_context(STANDING, table_friction=0.21), SimOptions(friction=0.9)
    )
    m, d = table_scene.model, table_scene.data
    mujoco.mj_resetData(m, d)
    q = table_scene.object_qpos
    d.qpos[q : q + 7] = free_joint_qpos(table_scene.com_obj, table_scene.pose_world_obj)
    d.qpos[q + 2] -= 1e-4
    m.body_pos[table_scene.tcp_body] = [0.0, 0.0, 1.0]  # gripper well away
    mujoco.mj_forward(m, d)
    roles = table_scene.geom_role[d.contact.geom[: d.ncon]]
    on_table = np.flatnonzero((roles == 2).any(axis=1) & (roles == 0).any(axis=1))
    assert len(on_table) > 0
    np.testing.assert_allclose(d.contact.friction[on_table, 0], 0.21)


def test_grasp_above_the_object_misses_without_lifting(box, top_grasp):
    scene = _scene(box, STANDING)
    pose = top_grasp(scene, box, depth=-0.05)  # pads 5 cm above the top
    result = run_trial(scene, pose, "c0")
    assert result.outcome == "failure_missed"
    assert len(result.contact_force) == 0
    # Closed on nothing: the fingers travel their whole stroke, and no lift is simulated.
    assert result.finger_opening < 0.005
    assert result.sim_time < scene.options.close_time_max + 1e-9


def test_open_gripper_inside_the_object_is_object_collision(box, top_grasp):
    scene = _scene(box, STANDING)
    result = run_trial(scene, top_grasp(scene, box, depth=0.1), "c0")  # palm inside the box
    assert result.outcome == "object_collision"
    assert result.sim_time == 0.0


def test_gripper_under_the_table_is_collision(box):
    scene = _scene(box, STANDING)
    world = scene.pose_world_obj
    pose_world_tcp = SE3((0.3, 0.0, -0.02), (1.0, 0.0, 0.0, 0.0))  # beside the box, in the table
    result = run_trial(scene, world.inverse() @ pose_world_tcp, "c0")
    assert result.outcome == "collision"


def _unchecked_jaw(**values):
    """PG70 with values its checks refuse (a user model may hold any): the engine's own
    refusals are what is tested."""
    jaw = dataclasses.replace(PG70)
    for name, value in values.items():
        object.__setattr__(jaw, name, value)
    return jaw


def test_physics_blow_up_is_a_recorded_outcome_not_an_exception(box, top_grasp):
    jaw = _unchecked_jaw(grip_force=1e6)
    scene = build_scene(box, jaw, parse_context(STANDING), SimOptions(friction=0.8))
    result = run_trial(scene, top_grasp(scene, box), "c0")
    assert result.outcome == "sim_failure"
    assert result.reason
    # The steps taken before the blow-up are counted (they cost time like any other).
    assert result.steps == round(result.sim_time / scene.options.timestep) > 0


def test_an_acceleration_mujoco_rejects_is_a_sim_failure_naming_its_warning(
    box, top_grasp, tmp_path, monkeypatch
):
    monkeypatch.chdir(tmp_path)  # MuJoCo logs its warnings to MUJOCO_LOG.TXT here
    jaw = _unchecked_jaw(grip_force=1e12)  # qacc beyond MuJoCo's limit at once
    scene = build_scene(box, jaw, parse_context(STANDING), SimOptions(friction=0.8))
    result = run_trial(scene, top_grasp(scene, box), "c0")
    assert result.outcome == "sim_failure"
    assert result.reason == "MuJoCo warning: mjWARN_BADQACC (unstable simulation, state reset)"
    assert result.steps == 10  # stopped at the first check, not after the whole close


def test_a_control_mujoco_rejects_is_a_sim_failure_naming_its_warning(
    box, top_grasp, tmp_path, monkeypatch
):
    monkeypatch.chdir(tmp_path)  # MuJoCo logs its warnings to MUJOCO_LOG.TXT here
    # A lift of 1e30 m asks the lift actuator for a speed MuJoCo refuses (it zeroes the control).
    context = dataclasses.replace(parse_context(STANDING), lift_height=1e30)
    scene = build_scene(box, PG70, context, SimOptions())
    result = run_trial(scene, top_grasp(scene, box), "c0")
    assert result.outcome == "sim_failure"
    assert result.reason == "MuJoCo warning: mjWARN_BADCTRL"


def test_a_sphere_wider_than_the_jaw_never_succeeds():
    sphere = load_object("sphere:0.05")  # 10 cm across; the jaw opens 6.8 cm
    outcomes = []
    for context in ("free_float", "table:0"):
        scene = _scene(sphere, context)
        table = run_batch(scene, sphere.mesh, sphere.name, "c0", 3, np.arange(400))
        outcomes += table.column("outcome").to_pylist()
    simulated = [o for o in outcomes if o not in ("collision", "object_collision")]
    assert len(simulated) > 20  # the claim is about simulated grasps, so there must be some
    assert "success" not in outcomes


def test_mug_free_float_success_rate_is_neither_zero_nor_one():
    mug = load_object("mug")
    scene = _scene(mug, "free_float")
    outcomes = run_batch(scene, mug.mesh, mug.name, "c0", 0, np.arange(600))
    outcomes = outcomes.column("outcome").to_pylist()
    simulated = [o for o in outcomes if o not in ("collision", "object_collision")]
    rate = simulated.count("success") / len(simulated)
    assert 0.0 < rate < 1.0


def test_table_contexts_produce_collisions_with_the_table():
    mug = load_object("mug")
    for context in ("table:0", "table:2"):
        scene = _scene(mug, context)
        outcomes = run_batch(scene, mug.mesh, mug.name, "c0", 0, np.arange(300))
        assert "collision" in outcomes.column("outcome").to_pylist()


def test_same_hypothesis_same_result_whatever_ran_before(box, top_grasp):
    scene = _scene(box, STANDING)
    pose = top_grasp(scene, box)
    first = run_trial(scene, pose, "c0")
    run_trial(scene, top_grasp(scene, box, depth=0.1), "c0")
    run_batch(scene, box.mesh, box.name, "c0", 1, np.arange(30))
    again = run_trial(scene, pose, "c0")
    assert again.outcome == first.outcome
    np.testing.assert_array_equal(again.contact_pos, first.contact_pos)
    assert again.finger_opening == first.finger_opening


@pytest.mark.parametrize("sampler, n", [("surface", 600), ("top_down", 60)])
def test_a_hypothesis_gives_the_same_row_alone_or_in_a_batch(sampler, n):
    # A lone row and the same row among many must go through identical arithmetic (a BLAS
    # matrix product rounds them differently), so resuming a single missing id reproduces it.
    from grasplens.runner import RunConfig

    obj = "mug" if sampler == "surface" else "triangle"
    gripper = "parallel_jaw" if sampler == "surface" else "soft_hand"
    config = RunConfig(
        objects=(obj,), contexts=("table:0",), hypotheses=n, gripper=gripper, sampler=sampler
    )
    model = load_run_objects(config)[0]
    scene = build_scene(model, config.make_gripper(), config.context("table:0"), config.sim)
    make = config.make_sampler(scene.pose_world_obj)
    preshape = config.resolved_preshapes()[0]
    ids = np.arange(n)

    def rows(batch):
        table = run_batch(scene, model.mesh, model.name, preshape, 0, batch, sampler=make)
        return table.drop_columns(["wall_time"]).to_pandas()

    together = rows(ids)
    alone = pd.concat([rows(ids[k : k + 1]) for k in range(len(ids))], ignore_index=True)
    pd.testing.assert_frame_equal(together, alone, check_exact=True)


def test_a_stored_hypothesis_replays_its_stored_trial_bit_for_bit(tmp_path):
    # What explanations and the benchmark rely on: SE3 keeps a unit quaternion's bits and
    # run_trial moves the pose into the world exactly as a batch does.
    from grasplens.database import read
    from grasplens.runner import RunConfig, simulate

    config = RunConfig(objects=("mug",), contexts=("table:0",), hypotheses=1500)
    simulate(config, tmp_path / "db", workers=1)
    df = read(tmp_path / "db")
    simulated = df[~df.outcome.isin(["collision", "object_collision"])]
    assert len(simulated) > 40
    model = load_run_objects(config)[0]
    scene = build_scene(model, config.make_gripper(), config.context("table:0"), config.sim)
    for row in simulated.itertuples():
        quat = (row.quat_w, row.quat_x, row.quat_y, row.quat_z)
        pose = SE3((row.pos_x, row.pos_y, row.pos_z), quat)
        assert pose.quat == quat
        result = run_trial(scene, pose, row.preshape)
        assert (result.outcome, result.steps) == (row.outcome, row.steps)
        assert result.contact_force.tolist() == list(row.contact_force)


def test_trial_result_has_an_attribute_for_every_stored_result_column():
    stored = [c for c in TRIAL_COLUMNS if c.origin in (Origin.RESULT, Origin.CONTACTS)]
    result = TrialResult("success")
    for column in stored:
        value = getattr(result, column.name)
        # Each default is storable as its column's type (an empty contact array as []).
        plain = value.tolist() if isinstance(value, np.ndarray) else value
        assert len(pa.array([plain], type=column.type)) == 1, column.name
    # Nothing a trial records is left out of the database.
    assert {f.name for f in dataclasses.fields(TrialResult)} <= {c.name for c in stored}


@dataclasses.dataclass
class _WithMargin(TrialResult):
    """A trial result with one more measurement, as a new stored metric adds it."""

    grip_margin: float = float("nan")


def test_a_column_added_to_the_one_definition_is_stored_in_every_row(box):
    added = Column("grip_margin", pa.float64(), "force margin before slip, newtons", Origin.RESULT)
    columns = (*TRIAL_COLUMNS, added)
    scene = _scene(box, STANDING)
    ids = np.arange(40)
    hypotheses = SurfaceSampler().sample(box.mesh, 5, ids)
    pos, quat = tcp_in_world(scene, hypotheses.pos, hypotheses.quat)
    results = []
    for k in range(len(ids)):
        plain = run_trial_world(scene, pos[k], quat[k], "c0")
        fields = {f.name: getattr(plain, f.name) for f in dataclasses.fields(plain)}
        results.append(_WithMargin(**fields, grip_margin=0.5 * k))
    table = trial_table(scene, box.name, "c0", 5, hypotheses, results, columns=columns)

    assert table.schema.equals(schema_of(columns), check_metadata=True)
    assert table.column("grip_margin").to_pylist() == [0.5 * k for k in range(len(ids))]
    # Every result column holds the attribute of the same name, row by row.
    df = table.to_pandas()
    for name in names_of(Origin.RESULT, columns):
        expected = pd.Series([getattr(r, name) for r in results], name=name)
        pd.testing.assert_series_equal(df[name], expected, check_dtype=False, check_exact=True)
    assert {r.outcome for r in results} > {"object_collision"}  # some trials really ran
    # The stored columns are exactly those of an ordinary batch.
    ordinary = run_batch(scene, box.mesh, box.name, "c0", 5, ids, prefilter=False)
    pd.testing.assert_frame_equal(
        table.drop_columns(["grip_margin", "wall_time"]).to_pandas(),
        ordinary.drop_columns(["wall_time"]).to_pandas(),
        check_exact=True,
    )


def test_run_batch_takes_the_prefilter_switch_by_name_only(box):
    scene = _scene(box)
    with pytest.raises(TypeError, match="positional"):
        run_batch(scene, box.mesh, box.name, "c0", 0, np.arange(2), None, False)


def test_a_scene_keeps_what_its_trials_share_in_named_fields(box, top_grasp):
    scene = _scene(box, STANDING)
    assert scene.cache.views is None and not scene.cache.plans
    run_batch(scene, box.mesh, box.name, "c0", 0, np.arange(30))
    cache = scene.cache
    assert set(cache.qpos0) == set(cache.plans) == set(cache.overlap_filters) == {"c0"}
    assert not cache.qpos0["c0"].flags.writeable  # shared by every trial
    first = run_trial(scene, top_grasp(scene, box), "c0")
    # A replaced MjData gets views of its own, and the same result.
    scene.data = mujoco.MjData(scene.model)
    again = run_trial(scene, top_grasp(scene, box), "c0")
    assert scene.cache.views is not None and scene.cache.views.data is scene.data
    assert (again.outcome, again.steps) == (first.outcome, first.steps) == ("success", again.steps)
    np.testing.assert_array_equal(again.contact_force, first.contact_force)


def test_close_grasp_leaves_the_scene_where_the_trial_lifts_from(box, top_grasp):
    scene = _scene(box, STANDING)
    pose = top_grasp(scene, box)
    result = run_trial(scene, pose, "c0")
    assert result.outcome == "success"
    assert close_grasp(scene, pose, "c0") is None
    d = scene.data
    # The fingers stopped on the box as in the trial; nothing has been lifted yet.
    assert scene.gripper.opening(d.qpos[scene.joint_qpos]) == result.finger_opening
    assert d.time < result.sim_time and abs(d.qpos[scene.lift_qpos]) < 1e-4  # m
    inside = SE3((0.0, 0.0, 0.0), pose.quat)  # the open gripper around the box's centre
    assert close_grasp(scene, inside, "c0") == "object_collision"

"""The overlap pre-filter: it never flags a pose MuJoCo would not call an object collision.

Everything is checked against MuJoCo itself: the built-in scenes through the trial's own
collision check, the hand-built boxes through a two-body MJCF model.
"""

from __future__ import annotations

import functools

import mujoco
import numpy as np
import pandas as pd
import pytest

from grasplens.errors import GripperError, SimulationError
from grasplens.geometry.se3 import quat_multiply, quat_to_matrix, random_quaternion
from grasplens.runner import RunConfig
from grasplens.runner.config import load_run_objects
from grasplens.sim import SimOptions, build_scene, run_batch
from grasplens.sim.prefilter import OverlapFilter
from grasplens.sim.trial import open_gripper_collision, run_trial_world

N_HYPOTHESES = 2000
BOX, SPHERE = int(mujoco.mjtGeom.mjGEOM_BOX), int(mujoco.mjtGeom.mjGEOM_SPHERE)
SAFETY = 1e-3
THRESHOLD = SimOptions().collision_tolerance + SAFETY  # what from_scene uses by default
HALF = np.array([0.5, 0.5, 0.5])  # unit boxes
IDENTITY = np.array([1.0, 0.0, 0.0, 0.0])


def _quat_about(axis: str, angle: float) -> np.ndarray:
    """wxyz quaternion of a rotation by ``angle`` (rad) about the x, y or z axis."""
    q = np.zeros(4)
    q[0] = np.cos(angle / 2)
    q[1 + "xyz".index(axis)] = np.sin(angle / 2)
    return q


# --- built-in scenes against the trial's collision check ---------------------------------------


@functools.cache
def _case(gripper: str, obj: str, context: str):
    """(config, scene, world TCP positions, world TCP quaternions) of the run's hypotheses."""
    config = RunConfig(
        objects=(obj,), contexts=(context,), hypotheses=N_HYPOTHESES, gripper=gripper
    )
    model = load_run_objects(config)[0]
    scene = build_scene(model, config.make_gripper(), config.context(context), config.sim)
    h = config.make_sampler(scene.pose_world_obj).sample(model.mesh, 0, np.arange(N_HYPOTHESES))
    w = scene.pose_world_obj
    pos_world = h.pos @ w.rotation.T + w.translation
    quat_world = quat_multiply(np.array(w.quat), h.quat)
    return config, scene, pos_world, quat_world


def _mujoco_object_collision(scene, pos_world, quat_world, preshape) -> np.ndarray:
    """(B,) bool: MuJoCo's check of the open gripper calls the pose an object collision."""
    return np.array(
        [
            open_gripper_collision(scene, p, q, preshape) == "object_collision"
            for p, q in zip(pos_world, quat_world, strict=True)
        ]
    )


def _assert_flags_are_object_collisions(scene, pos_world, quat_world, preshape, flags):
    """Every flagged pose is an object collision by MuJoCo, through run_trial_world."""
    outcomes = {
        int(k): run_trial_world(scene, pos_world[k], quat_world[k], preshape).outcome
        for k in np.flatnonzero(flags)
    }
    wrong = {k: o for k, o in outcomes.items() if o != "object_collision"}
    assert not wrong, f"flagged but not an object collision by MuJoCo: {wrong}"


SCENES = [
    ("parallel_jaw", "mug", "free_float"),
    ("parallel_jaw", "mug", "table:0"),
    ("parallel_jaw", "box", "free_float"),
    ("parallel_jaw", "box", "table:0"),
    ("parallel_jaw", "cylinder", "free_float"),
    ("parallel_jaw", "cylinder", "table:0"),
    ("parallel_jaw", "sphere", "table:0"),  # box (pad) - sphere pairs
    ("sdh", "mug", "table:0"),
    ("sdh", "box", "free_float"),
    ("soft_hand", "mug", "table:0"),
    ("soft_hand", "box", "table:0"),
]


@pytest.mark.parametrize(("gripper", "obj", "context"), SCENES)
def test_flagged_hypotheses_are_object_collisions_by_mujoco(gripper, obj, context):
    config, scene, pos_world, quat_world = _case(gripper, obj, context)
    preshapes = config.make_gripper().preshapes  # every preshape of the gripper
    for preshape in preshapes:
        overlap = OverlapFilter.from_scene(scene, preshape)
        flags = overlap.sure_object_overlap(pos_world, quat_world)
        assert flags.shape == (N_HYPOTHESES,) and flags.dtype == bool
        if obj == "cylinder":  # boxes against a cylinder: nothing the filter decides
            assert overlap.n_pairs == 0 and not flags.any()
        else:
            assert overlap.n_pairs > 0 and flags.any()
        _assert_flags_are_object_collisions(scene, pos_world, quat_world, preshape, flags)


def test_filter_catches_most_object_collisions_of_the_mug():
    config, scene, pos_world, quat_world = _case("parallel_jaw", "mug", "table:0")
    preshape = config.resolved_preshapes()[0]
    flags = OverlapFilter.from_scene(scene, preshape).sure_object_overlap(pos_world, quat_world)
    mujoco_hits = _mujoco_object_collision(scene, pos_world, quat_world, preshape)
    assert not (flags & ~mujoco_hits).any()
    fraction = flags.sum() / mujoco_hits.sum()
    print(
        f"mug/parallel_jaw/table:0: MuJoCo object collisions {mujoco_hits.sum()} of "
        f"{N_HYPOTHESES}, flagged {flags.sum()} ({fraction:.1%} of them)"
    )
    assert fraction >= 0.5


@pytest.mark.parametrize("obj", ["mug", "box"])
def test_random_poses_near_the_object_agree_with_mujoco(obj):
    # Arbitrary orientations and distances, so many poses graze the object.
    config, scene, _, _ = _case("parallel_jaw", obj, "table:0")
    rng = np.random.default_rng(7)
    n = 3000
    direction = rng.normal(size=(n, 3))
    direction /= np.linalg.norm(direction, axis=1, keepdims=True)
    pos_world = scene.pose_world_obj.translation + direction * rng.uniform(0.0, 0.15, (n, 1))
    quat_world = random_quaternion(rng, n)
    preshape = config.resolved_preshapes()[0]
    flags = OverlapFilter.from_scene(scene, preshape).sure_object_overlap(pos_world, quat_world)
    mujoco_hits = _mujoco_object_collision(scene, pos_world, quat_world, preshape)
    assert not (flags & ~mujoco_hits).any()
    assert 0.2 * mujoco_hits.sum() < flags.sum()  # the test is not vacuous
    assert mujoco_hits.sum() < n  # nor are all poses collisions


def test_from_scene_restores_the_model_and_leaves_the_data_alone():
    _, scene, pos_world, quat_world = _case("parallel_jaw", "box", "free_float")
    m, d = scene.model, scene.data
    m.body_pos[scene.tcp_body] = pos_world[0]
    m.body_quat[scene.tcp_body] = quat_world[0]
    d.qpos[:] = 0.25
    OverlapFilter.from_scene(scene, "c0")
    np.testing.assert_array_equal(m.body_pos[scene.tcp_body], pos_world[0])
    np.testing.assert_array_equal(m.body_quat[scene.tcp_body], quat_world[0])
    np.testing.assert_array_equal(d.qpos, 0.25)


def test_disabled_contacts_disable_the_filter():
    _, scene, pos_world, quat_world = _case("parallel_jaw", "box", "table:0")
    m = scene.model
    saved = m.opt.disableflags
    try:
        m.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
        overlap = OverlapFilter.from_scene(scene, "c0")
    finally:
        m.opt.disableflags = saved
    assert overlap.n_pairs == 0
    assert not overlap.sure_object_overlap(pos_world, quat_world).any()


# --- hand-built boxes with known answers ------------------------------------------------------


def _filter(obj_pos, obj_quat=IDENTITY, obj_type=BOX, obj_size=HALF, threshold=THRESHOLD):
    """A filter with one unit box at the TCP origin and one object geom."""
    return OverlapFilter(
        threshold,
        gripper_type=[BOX],
        gripper_pos=[[0.0, 0.0, 0.0]],
        gripper_rot=[np.eye(3)],
        gripper_size=[HALF],
        object_type=[obj_type],
        object_pos=[obj_pos],
        object_rot=[quat_to_matrix(np.asarray(obj_quat, float))],
        object_size=[obj_size],
    )


def _flag(overlap: OverlapFilter, tcp_pos=(0.0, 0.0, 0.0), tcp_quat=IDENTITY) -> bool:
    return bool(overlap.sure_object_overlap(np.array([tcp_pos]), np.array([tcp_quat]))[0])


@functools.cache
def _two_bodies(type_2: str) -> tuple[mujoco.MjModel, mujoco.MjData]:
    xml = f"""<mujoco><worldbody>
      <body><freejoint/><geom type="box" size="0.5 0.5 0.5"/></body>
      <body><freejoint/><geom type="{type_2}" size="0.5 0.5 0.5"/></body>
    </worldbody></mujoco>"""
    model = mujoco.MjModel.from_xml_string(xml)
    return model, mujoco.MjData(model)


def _mujoco_depth(tcp_pos, tcp_quat, obj_pos, obj_quat, obj_type="box", obj_size=HALF):
    """Deepest penetration MuJoCo reports between a unit box at the TCP and the object geom
    (0 without contact)."""
    m, d = _two_bodies(obj_type)
    m.geom_size[1] = obj_size
    d.qpos[:] = np.concatenate([tcp_pos, tcp_quat, obj_pos, obj_quat])
    mujoco.mj_kinematics(m, d)
    mujoco.mj_collision(m, d)
    return max([-d.contact.dist[i] for i in range(d.ncon)], default=0.0)


@pytest.mark.parametrize(
    "depth", [0.0, 5e-4, THRESHOLD - 1e-6, THRESHOLD + 1e-6, 2e-3, 0.1, 0.5, 0.99]
)
def test_boxes_overlapping_along_one_axis_are_flagged_iff_deeper_than_the_threshold(depth):
    obj_pos = np.array([1.0 - depth, 0.0, 0.0])
    assert _mujoco_depth((0, 0, 0), IDENTITY, obj_pos, IDENTITY) == pytest.approx(depth, abs=1e-9)
    expected = depth > THRESHOLD
    assert _flag(_filter(obj_pos)) is expected
    # The same, moving the TCP instead of the object, along z after a quarter turn about y.
    overlap = _filter(np.zeros(3))
    tcp_pos = (0.0, 0.0, -(1.0 - depth))
    assert _flag(overlap, tcp_pos, _quat_about("y", np.pi / 2)) is expected


@pytest.mark.parametrize("depth", [5e-4, THRESHOLD - 1e-6, THRESHOLD + 1e-6, 0.01, 0.2])
def test_box_turned_45_degrees_pokes_an_edge_into_a_face(depth):
    # Turned 45 degrees about z, the object box reaches sqrt(2)/2 along x.
    reach = 0.5 + np.sqrt(0.5)
    obj_pos, obj_quat = np.array([reach - depth, 0.0, 0.0]), _quat_about("z", np.pi / 4)
    assert _mujoco_depth((0, 0, 0), IDENTITY, obj_pos, obj_quat) == pytest.approx(depth, abs=1e-9)
    assert _flag(_filter(obj_pos, obj_quat)) is (depth > THRESHOLD)
    # Turning the TCP (the gripper box) instead, about the same axis.
    tcp_pos = -obj_pos
    assert _flag(_filter(np.zeros(3)), tcp_pos, obj_quat) is (depth > THRESHOLD)


@pytest.mark.parametrize("depth", [5e-4, THRESHOLD - 1e-6, THRESHOLD + 1e-6, 0.01])
def test_crossed_edges_need_the_edge_axes(depth):
    # Gripper box turned 45 degrees about y (top edge along y at height sqrt(2)/2), object box
    # turned 45 degrees about x above it (bottom edge along x): the edges cross, and the depth
    # is along z, the cross product of the edges. Every face axis overlaps by more than 0.3 m,
    # so a face-only test would flag even the shallow poses.
    obj_pos, obj_quat = np.array([0.0, 0.0, np.sqrt(2.0) - depth]), _quat_about("x", np.pi / 4)
    tcp_quat = _quat_about("y", np.pi / 4)
    assert _mujoco_depth((0, 0, 0), tcp_quat, obj_pos, obj_quat) == pytest.approx(depth, abs=1e-9)
    assert _flag(_filter(obj_pos, obj_quat), tcp_quat=tcp_quat) is (depth > THRESHOLD)


def test_separated_boxes_are_never_flagged():
    rng = np.random.default_rng(3)
    n = 2000
    # Centres at least sqrt(3) (the sum of the bounding-sphere radii) apart, any orientation.
    direction = rng.normal(size=(n, 3))
    direction /= np.linalg.norm(direction, axis=1, keepdims=True)
    tcp_pos = direction * rng.uniform(np.sqrt(3.0), 3.0, (n, 1))
    overlap = _filter(np.zeros(3), random_quaternion(rng))
    assert not overlap.sure_object_overlap(tcp_pos, random_quaternion(rng, n)).any()
    # Faces touching or a hair apart, edges just apart.
    for gap in (0.0, 1e-9, 1e-6):
        assert not _flag(_filter(np.array([1.0 + gap, 0.0, 0.0])))
        edge = np.array([0.5 + np.sqrt(0.5) + gap, 0.0, 0.0])
        assert not _flag(_filter(edge, _quat_about("z", np.pi / 4)))


@pytest.mark.parametrize("depth", [5e-4, THRESHOLD + 1e-6, 0.3, 0.7])
def test_sphere_against_box_depth(depth):
    # A sphere of radius 0.5 whose centre is 1 - depth from the box centre along x; at depth
    # 0.7 the centre is inside the box, 0.2 from its face, so the depth is 0.5 + 0.2.
    sphere = dict(obj_type=SPHERE, obj_size=np.array([0.5, 0.0, 0.0]))
    obj_pos = np.array([1.0 - depth, 0.0, 0.0])
    mj_depth = _mujoco_depth((0, 0, 0), IDENTITY, obj_pos, IDENTITY, "sphere", sphere["obj_size"])
    assert mj_depth == pytest.approx(depth, abs=1e-9)
    assert _flag(_filter(obj_pos, **sphere)) is (depth > THRESHOLD)
    # Off a corner, every axis overlaps but the sphere may still be apart: its centre is
    # sqrt(3) * a from the corner.
    for a, expected in ((0.3, False), (0.28, True)):  # depth 0.5 - sqrt(3) a: -0.02, 0.015
        corner = np.full(3, 0.5 + a)
        mj_depth = _mujoco_depth(
            (0, 0, 0), IDENTITY, corner, IDENTITY, "sphere", sphere["obj_size"]
        )
        assert mj_depth == pytest.approx(max(0.0, 0.5 - np.sqrt(3) * a), abs=1e-9)
        assert _flag(_filter(corner, **sphere)) is expected


def _flag_pair(threshold, size_1, pos_1, quat_1, type_2, pos_2, rot_2, size_2) -> bool:
    """Whether the filter flags a box (size_1) at TCP pose (pos_1, quat_1) against a geom."""
    overlap = OverlapFilter(
        threshold, [BOX], [[0, 0, 0]], [np.eye(3)], [size_1], [type_2], [pos_2], [rot_2], [size_2]
    )
    return _flag(overlap, pos_1, quat_1)


@pytest.mark.parametrize("obj_type", ["box", "sphere"])
def test_never_deeper_than_mujoco_reports_for_random_pairs(obj_type):
    # The safety claim itself: at a threshold just above the depth MuJoCo reports, nothing is
    # flagged, for random sizes, poses and orientations (some aligned or nearly so).
    rng = np.random.default_rng(11)
    type_2 = BOX if obj_type == "box" else SPHERE
    m, d = _two_bodies(obj_type)
    found = 0
    for _ in range(300):
        size_1 = rng.uniform(0.002, 0.1, 3)
        size_2 = rng.uniform(0.002, 0.1, 3)
        if obj_type == "sphere":
            size_2[1:] = 0.0
        m.geom_size[0], m.geom_size[1] = size_1, size_2
        m.geom_rbound[0] = np.linalg.norm(size_1)
        m.geom_rbound[1] = np.linalg.norm(size_2) if obj_type == "box" else size_2[0]
        quat_1, quat_2 = random_quaternion(rng), random_quaternion(rng)
        if rng.random() < 0.3:  # aligned, or within 1e-7 rad
            quat_2 = quat_1 + rng.normal(0.0, 1e-7, 4) * (rng.random() < 0.5)
            quat_2 /= np.linalg.norm(quat_2)
        pos_1 = rng.normal(0.0, 0.01, 3)
        pos_2 = pos_1 + rng.normal(0.0, 0.05, 3)
        d.qpos[:] = np.concatenate([pos_1, quat_1, pos_2, quat_2])
        mujoco.mj_kinematics(m, d)
        mujoco.mj_collision(m, d)
        mj_depth = max([-d.contact.dist[i] for i in range(d.ncon)], default=0.0)
        pair = (type_2, d.geom_xpos[1].copy(), d.geom_xmat[1].reshape(3, 3).copy(), size_2)
        assert not _flag_pair(mj_depth + 1e-9, size_1, pos_1, quat_1, *pair)
        found += mj_depth > 1e-6 and _flag_pair(mj_depth - 1e-6, size_1, pos_1, quat_1, *pair)
    assert found > 100  # and most of the time the exact test finds that very depth


def test_unnormalised_quaternions_are_normalised_and_bad_values_never_flagged():
    overlap = _filter(np.array([0.5, 0.0, 0.0]))
    quat = np.array([2 * IDENTITY, [np.nan, 0, 0, 0], [0, 0, 0, 0], IDENTITY])
    pos = np.array([[0.0, 0, 0], [0, 0, 0], [0, 0, 0], [np.inf, 0, 0]])
    np.testing.assert_array_equal(
        overlap.sure_object_overlap(pos, quat), [True, False, False, False]
    )
    assert overlap.sure_object_overlap(np.zeros((0, 3)), np.zeros((0, 4))).shape == (0,)


def test_large_batches_match_small_ones():
    _, scene, pos_world, quat_world = _case("parallel_jaw", "mug", "table:0")
    overlap = OverlapFilter.from_scene(scene, "c0")
    pos_big, quat_big = np.tile(pos_world, (3, 1)), np.tile(quat_world, (3, 1))
    flags = overlap.sure_object_overlap(pos_world, quat_world)
    np.testing.assert_array_equal(overlap.sure_object_overlap(pos_big, quat_big), np.tile(flags, 3))
    np.testing.assert_array_equal(
        overlap.sure_object_overlap(pos_world[:7], quat_world[:7]), flags[:7]
    )


# --- bad input ---------------------------------------------------------------------------------


def test_wrong_shapes_name_the_expected_shape():
    overlap = _filter(np.array([0.5, 0.0, 0.0]))
    with pytest.raises(SimulationError, match=r"pos_world_tcp has shape \(3,\); expected \(B, 3\)"):
        overlap.sure_object_overlap(np.zeros(3), np.zeros((1, 4)))
    with pytest.raises(
        SimulationError, match=r"pos_world_tcp has shape \(2, 4\); expected \(B, 3\)"
    ):
        overlap.sure_object_overlap(np.zeros((2, 4)), np.zeros((2, 4)))
    with pytest.raises(
        SimulationError, match=r"quat_world_tcp has shape \(2, 3\); expected \(B, 4\)"
    ):
        overlap.sure_object_overlap(np.zeros((2, 3)), np.zeros((2, 3)))
    with pytest.raises(SimulationError, match=r"2 rows and quat_world_tcp 3; expected \(B, 3\)"):
        overlap.sure_object_overlap(np.zeros((2, 3)), np.zeros((3, 4)))


def test_bad_safety_and_preshape_are_refused():
    _, scene, _, _ = _case("parallel_jaw", "box", "free_float")
    with pytest.raises(SimulationError, match=r"safety=-0.001 m; expected a number >= 0"):
        OverlapFilter.from_scene(scene, "c0", safety=-1e-3)
    with pytest.raises(GripperError, match="has no preshape 'nope'"):
        OverlapFilter.from_scene(scene, "nope")


# --- in a batch --------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "gripper, preshape", [("parallel_jaw", "c0"), ("sdh", "cpar"), ("soft_hand", "open")]
)
def test_a_batch_gives_the_same_rows_with_and_without_the_filter(gripper, preshape):
    config = RunConfig(objects=("mug",), contexts=("table:0",), hypotheses=600, gripper=gripper)
    obj = load_run_objects(config)[0]
    scene = build_scene(obj, config.make_gripper(), config.context("table:0"), config.sim)
    sampler = config.make_sampler(scene.pose_world_obj)
    ids = np.arange(600)
    fast, slow = (
        run_batch(scene, obj.mesh, obj.name, preshape, 0, ids, sampler, prefilter=on)
        .drop_columns(["wall_time"])
        .to_pandas()
        for on in (True, False)
    )
    pd.testing.assert_frame_equal(fast, slow)
    assert (fast.outcome == "object_collision").sum() > 100


# --- the environment: planes, boxes and meshes of any context --------------------------------

_BESIDE = None  # set by _user_context


def _user_context():
    """A user context: a tilted support, a box obstacle beside the object, a mesh rock."""
    from grasplens.geometry.se3 import SE3
    from grasplens.sim.contexts import Box, Context, MeshElement, Placement, Plane

    rock = ((0.0, 0.0, 0.0), (0.05, 0.0, 0.0), (0.0, 0.05, 0.0), (0.0, 0.0, 0.05))
    return Context(
        "beside_box",
        gravity=9.81,
        elements=(
            Plane("ground", SE3(pos=(0.0, 0.0, -0.002), quat=(0.999, 0.02, 0.01, 0.0))),
            Box("crate", (0.03, 0.1, 0.06), SE3(pos=(0.09, 0.0, 0.06), quat=(0.98, 0, 0, 0.2))),
            MeshElement("rock", rock, pose=SE3(pos=(-0.12, 0.0, 0.0))),
        ),
        placement=Placement.resting(0),
    )


@functools.cache
def _env_case(gripper: str, obj: str, context: str):
    """(config, scene, world TCP positions, world TCP quaternions): the run's hypotheses and as
    many random poses near the object (many graze the elements)."""
    config = RunConfig(objects=(obj,), contexts=("free_float",), hypotheses=1000, gripper=gripper)
    model = load_run_objects(config)[0]
    ctx = _user_context() if context == "user" else config.context(context)
    scene = build_scene(model, config.make_gripper(), ctx, config.sim)
    h = config.make_sampler(scene.pose_world_obj).sample(model.mesh, 0, np.arange(1000))
    w = scene.pose_world_obj
    rng = np.random.default_rng(5)
    direction = rng.normal(size=(1000, 3))
    direction /= np.linalg.norm(direction, axis=1, keepdims=True)
    pos_world = np.concatenate(
        [
            h.pos @ w.rotation.T + w.translation,
            w.translation + direction * rng.uniform(0, 0.2, (1000, 1)),
        ]
    )
    quat_world = np.concatenate(
        [quat_multiply(np.array(w.quat), h.quat), random_quaternion(rng, 1000)]
    )
    return config, scene, pos_world, quat_world


ENV_SCENES = [
    ("parallel_jaw", "mug", "table:0"),
    ("parallel_jaw", "mug", "bin:0"),
    ("parallel_jaw", "box", "shelf:0"),
    ("parallel_jaw", "cylinder", "user"),
    ("sdh", "mug", "bin:0"),
    ("sdh", "box", "shelf:0"),
    ("soft_hand", "mug", "shelf:0"),
    ("soft_hand", "box", "user"),
]


@pytest.mark.parametrize(("gripper", "obj", "context"), ENV_SCENES)
def test_environment_flags_are_collisions_by_mujoco(gripper, obj, context):
    config, scene, pos_world, quat_world = _env_case(gripper, obj, context)
    preshape = config.resolved_preshapes()[0]
    overlap = OverlapFilter.from_scene(scene, preshape)
    assert overlap.n_environment_pairs > 0
    on_env = overlap.sure_environment_collision(pos_world, quat_world)
    on_object = overlap.sure_object_overlap(pos_world, quat_world)
    assert on_env.shape == (len(pos_world),) and on_env.dtype == bool
    verdicts = np.array(
        [
            open_gripper_collision(scene, p, q, preshape) or "none"
            for p, q in zip(pos_world, quat_world, strict=True)
        ]
    )
    wrong = {int(k): verdicts[k] for k in np.flatnonzero(on_env & (verdicts != "collision"))}
    assert not wrong, f"flagged as environment collisions but MuJoCo says: {wrong}"
    wrong = {
        int(k): verdicts[k] for k in np.flatnonzero(on_object & (verdicts != "object_collision"))
    }
    assert not wrong, f"flagged as object collisions but MuJoCo says: {wrong}"
    assert not (on_env & on_object).any()
    # Not vacuous: it finds a good share of MuJoCo's environment collisions.
    assert on_env.sum() > 0.5 * (verdicts == "collision").sum() > 0


def test_a_batch_with_environment_rejections_gives_the_same_rows():
    # What run_batch would store if it also rejected the flagged environment collisions: the
    # same rows as MuJoCo's own check (wall time aside).
    from grasplens.sim.trial import collision_result

    config, scene, pos_world, quat_world = _env_case("sdh", "mug", "bin:0")
    preshape = config.resolved_preshapes()[0]
    overlap = OverlapFilter.from_scene(scene, preshape)
    flags = overlap.sure_environment_collision(pos_world, quat_world)
    rejected = collision_result("collision")
    for k in np.flatnonzero(flags):
        simulated = run_trial_world(scene, pos_world[k], quat_world[k], preshape)
        assert (simulated.outcome, simulated.reason) == (rejected.outcome, rejected.reason)
        assert (simulated.steps, simulated.sim_time, len(simulated.contact_force)) == (0, 0.0, 0)


def test_mesh_elements_are_left_to_mujoco():
    from grasplens.geometry.se3 import SE3
    from grasplens.sim.contexts import Context, MeshElement

    rock = ((0.0, 0.0, 0.0), (0.3, 0.0, 0.0), (0.0, 0.3, 0.0), (0.0, 0.0, 0.3))
    ctx = Context("rock", elements=(MeshElement("rock", rock, pose=SE3((0.05, 0.0, 0.0))),))
    config = RunConfig(objects=("box",), hypotheses=10)
    scene = build_scene(load_run_objects(config)[0], config.make_gripper(), ctx, config.sim)
    overlap = OverlapFilter.from_scene(scene, "c0")
    assert overlap.n_environment_pairs == 0
    assert not overlap.sure_environment_collision(np.zeros((3, 3)), np.tile(IDENTITY, (3, 1))).any()


def test_free_float_and_disabled_contacts_decide_no_environment():
    _, scene, pos_world, quat_world = _case("parallel_jaw", "box", "free_float")
    overlap = OverlapFilter.from_scene(scene, "c0")
    assert overlap.n_environment_pairs == 0
    assert not overlap.sure_environment_collision(pos_world, quat_world).any()
    _, scene, pos_world, quat_world = _env_case("parallel_jaw", "mug", "bin:0")
    m = scene.model
    saved = m.opt.disableflags
    try:
        m.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
        overlap = OverlapFilter.from_scene(scene, "c0")
    finally:
        m.opt.disableflags = saved
    assert overlap.n_environment_pairs == 0
    assert not overlap.sure_environment_collision(pos_world, quat_world).any()


def test_environment_test_checks_shapes_and_ignores_bad_values():
    _, scene, _, _ = _env_case("parallel_jaw", "mug", "table:0")
    overlap = OverlapFilter.from_scene(scene, "c0")
    with pytest.raises(SimulationError, match=r"pos_world_tcp has shape \(3,\); expected \(B, 3\)"):
        overlap.sure_environment_collision(np.zeros(3), np.zeros((1, 4)))
    deep = np.array([[0.3, 0.3, -0.5]] * 3)  # far below the table, far from the object
    quat = np.array([IDENTITY, [np.nan, 0, 0, 0], [0, 0, 0, 0]])
    np.testing.assert_array_equal(
        overlap.sure_environment_collision(deep, quat), [True, False, False]
    )


@functools.cache
def _plane_and_box() -> tuple[mujoco.MjModel, mujoco.MjData]:
    xml = """<mujoco><worldbody>
      <geom type="plane" size="0 0 1"/>
      <body><freejoint/><geom type="box" size="0.5 0.5 0.5"/></body>
    </worldbody></mujoco>"""
    model = mujoco.MjModel.from_xml_string(xml)
    return model, mujoco.MjData(model)


def _half_space_flag(threshold, half, pos, quat) -> bool:
    """Whether the half-space test flags a box (half extents, TCP pose) below the plane z = 0."""
    from grasplens.sim.overlap_tests import HalfSpaces

    gripper = (np.array([BOX]), np.zeros((1, 3)), np.eye(3)[None], np.array([half]))
    planes = HalfSpaces(threshold, *gripper, np.array([[0.0, 0.0, 1.0]]), np.zeros(1), [(0, 0)])
    rot = quat_to_matrix(np.asarray(quat, float)[None] / np.linalg.norm(quat))
    return bool(planes.sure(np.asarray(pos, float)[None], rot)[0])


def test_half_space_depth_never_exceeds_what_mujoco_reports():
    # The safety claim for planes: at a threshold just above MuJoCo's deepest plane-box contact
    # nothing is flagged, for random boxes, including the ties (a cube turned 45 degrees puts
    # corners level with its centre, and MuJoCo's first four corners may miss the deepest).
    rng = np.random.default_rng(13)
    m, d = _plane_and_box()
    found = 0
    cases = [(np.full(3, 0.05), _quat_about("x", np.pi / 4)), (np.full(3, 0.05), IDENTITY)]
    cases += [(rng.uniform(0.002, 0.1, 3), random_quaternion(rng)) for _ in range(400)]
    for half, quat in cases:
        m.geom_size[1] = half
        m.geom_rbound[1] = np.linalg.norm(half)
        pos = np.array([0.0, 0.0, rng.uniform(-0.1, 0.1)])
        d.qpos[:] = np.concatenate([pos, quat])
        mujoco.mj_kinematics(m, d)
        mujoco.mj_collision(m, d)
        mj_depth = max([-d.contact.dist[i] for i in range(d.ncon)], default=0.0)
        assert not _half_space_flag(mj_depth + 1e-9, half, pos, quat)
        found += mj_depth > 1e-6 and _half_space_flag(mj_depth - 1e-6, half, pos, quat)
    assert found > 150  # and most of the time it finds that very depth

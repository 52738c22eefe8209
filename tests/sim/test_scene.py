"""Scene building: every built-in object compiles and steps in every context kind, every element
type compiles and steps, the environment is exactly what the context lists (free_float and
table:K as before), bins and shelves behave as they promise, a gripper that builds wrongly is
named."""

from __future__ import annotations

import dataclasses
import re

import mujoco
import numpy as np
import pytest

from grasplens.errors import ConfigError, SimulationError
from grasplens.geometry.se3 import SE3
from grasplens.grippers import PG70, GripperBuild, ParallelJaw
from grasplens.objects import BUILTIN_OBJECTS, load_object, stable_poses
from grasplens.sim import build_scene, parse_context, run_trial
from grasplens.sim.contexts import (
    BIN_CLEARANCE,
    BIN_WALL_HEIGHT,
    SHELF_CLEARANCE,
    Box,
    Context,
    FittedBox,
    MeshElement,
    Placement,
    Plane,
)
from grasplens.sim.scene import (
    CONTACT_SOLIMP,
    CONTACT_SOLREF,
    GeomRole,
    free_joint_qpos,
    object_bounds_world,
)

TETRAHEDRON = ((0.0, 0.0, 0.0), (0.06, 0.0, 0.0), (0.0, 0.06, 0.0), (0.0, 0.0, 0.06))


@pytest.mark.parametrize("name", BUILTIN_OBJECTS)
@pytest.mark.parametrize("context", ["free_float", "table:0", "table:1", "bin:0", "shelf:0"])
def test_builtin_objects_compile_and_rest(name, context):
    obj = load_object(name)
    ctx = parse_context(context)
    scene = build_scene(obj, PG70, ctx)
    m, d = scene.model, scene.data
    assert (scene.geom_role == GeomRole.OBJECT).sum() == len(obj.parts)
    assert (scene.geom_role == GeomRole.ENVIRONMENT).sum() == len(ctx.elements)
    np.testing.assert_allclose(m.body_mass[scene.object_body], obj.mass)
    mujoco.mj_resetData(m, d)
    q = scene.object_qpos
    d.qpos[q : q + 7] = free_joint_qpos(scene.com_obj, scene.pose_world_obj)
    m.body_pos[scene.tcp_body] = [0.0, 0.0, 1.0]  # gripper out of the way
    start = d.qpos[q : q + 3].copy()
    mujoco.mj_step(m, d, 250)  # 0.5 s
    # A stable pose is stable: the object stays where it was put (free float: nothing moves it).
    assert np.linalg.norm(d.qpos[q : q + 3] - start) < 2e-3
    assert np.all(np.isfinite(d.qpos))


def test_stable_pose_index_out_of_range_names_the_choices():
    obj = load_object("box")
    n = len(stable_poses(obj))
    with pytest.raises(ConfigError, match=rf"has {n} stable poses; expected an index from 0"):
        build_scene(obj, PG70, parse_context(f"table:{n}"))


def test_mesh_parts_compile():
    obj = load_object("box")
    hull = load_object(str(_write_mesh(obj)), decomposition="hull")
    scene = build_scene(hull, PG70, parse_context("table:0"))
    assert scene.model.nmesh == 1
    np.testing.assert_allclose(scene.model.body_mass[scene.object_body], hull.mass)


def _write_mesh(obj):
    import tempfile
    from pathlib import Path

    path = Path(tempfile.mkdtemp()) / "boxmesh.stl"
    obj.mesh.export(path)
    return path


@dataclasses.dataclass(frozen=True)
class _ThumblessJaw(ParallelJaw):
    """A user's gripper class whose build names a "thumb" joint it never adds to the spec."""

    name: str = "thumbless"
    servo_on_thumb: bool = False  # True: add an actuator on it; False: list it among the joints

    def build(self, spec: mujoco.MjSpec, base: mujoco.MjsBody) -> GripperBuild:
        build = super().build(spec, base)
        if self.servo_on_thumb:
            spec.add_actuator(name="thumb_servo", target="thumb", trntype=mujoco.mjtTrn.mjTRN_JOINT)
            return build
        return dataclasses.replace(build, joints=(*build.joints, "thumb"))


def test_a_gripper_whose_parts_do_not_compile_names_the_scene():
    expected = re.escape(
        "cannot compile scene of object 'box', gripper 'thumbless', context 'free_float': "
    )
    with pytest.raises(SimulationError, match=expected + ".*'thumb'"):
        build_scene(
            load_object("box"), _ThumblessJaw(servo_on_thumb=True), parse_context("free_float")
        )


def test_a_gripper_naming_a_joint_it_did_not_create_is_refused():
    with pytest.raises(SimulationError, match="gripper 'thumbless' did not create 'thumb'"):
        build_scene(load_object("box"), _ThumblessJaw(), parse_context("free_float"))


# --- the environment is the context's elements ------------------------------------------------


def _environment(scene) -> list[tuple[str, int]]:
    m = scene.model
    envs = np.flatnonzero(scene.geom_role == GeomRole.ENVIRONMENT)
    return [(m.geom(int(g)).name, int(m.geom_type[g])) for g in envs]


def test_table_is_the_one_plane_it_always_was():
    # What every stored table:K result was simulated with: geom 0, a plane named "table" at
    # z = 0, priority over the object, the table friction and the stiff contacts.
    scene = build_scene(load_object("box"), PG70, parse_context("table:0", table_friction=0.21))
    m = scene.model
    assert _environment(scene) == [("table", int(mujoco.mjtGeom.mjGEOM_PLANE))]
    assert m.geom("table").id == 0
    np.testing.assert_array_equal(m.geom_pos[0], [0, 0, 0])
    np.testing.assert_array_equal(m.geom_quat[0], [1, 0, 0, 0])
    np.testing.assert_array_equal(m.geom_friction[0], [0.21, 0.005, 0.0001])
    assert (m.geom_priority[0], m.geom_condim[0]) == (2, 3)
    np.testing.assert_array_equal(m.geom_solref[0], CONTACT_SOLREF)
    np.testing.assert_array_equal(m.geom_solimp[0], CONTACT_SOLIMP)
    free = build_scene(load_object("box"), PG70, parse_context("free_float"))
    assert _environment(free) == []
    assert free.model.ngeom == m.ngeom - 1


@pytest.mark.parametrize(
    "element",
    [
        Plane("slope", SE3(pos=(0.0, 0.0, -0.05), quat=(0.99, 0.1, 0.0, 0.0)), friction=0.6),
        Box("crate", (0.03, 0.08, 0.05), SE3(pos=(0.15, 0.0, 0.05)), friction=0.4),
        MeshElement("rock", TETRAHEDRON, pose=SE3(pos=(-0.2, 0.0, 0.0))),
        MeshElement(
            "rock", TETRAHEDRON, ((0, 2, 1), (0, 1, 3), (0, 3, 2), (1, 2, 3)), SE3((0.2, 0, 0))
        ),
        FittedBox("wall", (("high", 0.02), ("high", 0.04)), (("low", 0), ("high", 0)),
                  (("low", 0), ("high", 0.05)), friction=0.5),
    ],
    ids=["plane", "box", "mesh", "mesh-with-faces", "fitted-box"],
)  # fmt: skip
def test_every_element_type_compiles_and_steps(element):
    obj = load_object("cylinder")
    ctx = Context(
        "mine", gravity=9.81, elements=(Plane("floor"), element), placement=Placement.resting(0)
    )
    scene = build_scene(obj, PG70, ctx)
    m, d = scene.model, scene.data
    assert [name for name, _ in _environment(scene)] == ["floor", element.name]
    g = m.geom(element.name).id
    np.testing.assert_allclose(m.geom_friction[g, 0], element.friction)
    assert m.geom_priority[g] == 2 and scene.geom_role[g] == GeomRole.ENVIRONMENT
    if isinstance(element, Box | Plane):
        np.testing.assert_allclose(m.geom_pos[g], element.pose.pos, atol=1e-12)
    mujoco.mj_resetData(m, d)
    q = scene.object_qpos
    start = free_joint_qpos(scene.com_obj, scene.pose_world_obj)
    d.qpos[q : q + 7] = start
    m.body_pos[scene.tcp_body] = [0.0, 0.0, 1.0]  # gripper out of the way
    mujoco.mj_step(m, d, 250)
    assert np.all(np.isfinite(d.qpos))
    assert np.linalg.norm(d.qpos[q : q + 3] - start[:3]) < 2e-3


def test_placements_put_the_object_where_they_say():
    obj = load_object("box")
    resting = stable_poses(obj)[0].transform
    raised = build_scene(obj, PG70, Context("raised", placement=Placement.resting(0, 0.7)))
    np.testing.assert_allclose(raised.pose_world_obj.pos, np.add(resting.pos, [0, 0, 0.7]))
    assert raised.pose_world_obj.quat == resting.quat
    pose = SE3(pos=(0.1, -0.2, 0.3), quat=(0.0, 1.0, 0.0, 0.0))
    assert (
        build_scene(obj, PG70, Context("at", placement=Placement.at(pose))).pose_world_obj == pose
    )
    assert build_scene(obj, PG70, Context("free")).pose_world_obj == SE3()


def test_bin_walls_stand_the_clearance_away_from_the_resting_object():
    obj = load_object("mug")
    scene = build_scene(obj, PG70, parse_context("bin:0"))
    m = scene.model
    low, high = object_bounds_world(obj, scene.pose_world_obj)
    lo = {n: m.geom_pos[m.geom(n).id] - m.geom_size[m.geom(n).id] for n in ("wall_x_low",
          "wall_x_high", "wall_y_low", "wall_y_high")}  # fmt: skip
    hi = {n: m.geom_pos[m.geom(n).id] + m.geom_size[m.geom(n).id] for n in lo}
    np.testing.assert_allclose(low[0] - hi["wall_x_low"][0], BIN_CLEARANCE, atol=1e-9)
    np.testing.assert_allclose(lo["wall_x_high"][0] - high[0], BIN_CLEARANCE, atol=1e-9)
    np.testing.assert_allclose(low[1] - hi["wall_y_low"][1], BIN_CLEARANCE, atol=1e-9)
    np.testing.assert_allclose(lo["wall_y_high"][1] - high[1], BIN_CLEARANCE, atol=1e-9)
    for name in lo:
        np.testing.assert_allclose(hi[name][2] - low[2], BIN_WALL_HEIGHT, atol=1e-9)


def _side_grasp(scene, obj) -> SE3:
    """TCP pose (object frame) of a grasp from world +x, horizontal, at the object's mid-height:
    the palm sits beyond the object's +x side."""
    world = scene.pose_world_obj
    low, high = object_bounds_world(obj, world)
    centre = (low + high) / 2
    z_axis, x_axis = np.array([-1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0])
    rot = np.column_stack([x_axis, np.cross(z_axis, x_axis), z_axis])
    pose_world_tcp = SE3.from_matrix(np.block([[rot, centre[:, None]], [0, 0, 0, 1]]))
    return world.inverse() @ pose_world_tcp


def test_in_a_bin_an_approach_through_a_wall_collides():
    obj = load_object("cylinder")
    on_table = build_scene(obj, PG70, parse_context("table:0"))
    assert run_trial(on_table, _side_grasp(on_table, obj), "c0").outcome == "success"
    in_bin = build_scene(obj, PG70, parse_context("bin:0"))
    result = run_trial(in_bin, _side_grasp(in_bin, obj), "c0")
    assert result.outcome == "collision" and "environment" in result.reason


def test_on_a_shelf_an_approach_from_above_collides_with_the_board(top_grasp):
    obj = load_object("cylinder")
    on_table = build_scene(obj, PG70, parse_context("table:0"))
    assert run_trial(on_table, top_grasp(on_table, obj), "c0").outcome == "success"
    shelf = build_scene(obj, PG70, parse_context("shelf:0"))
    board = shelf.model.geom("board").id
    low, high = object_bounds_world(obj, shelf.pose_world_obj)
    underside = shelf.model.geom_pos[board, 2] - shelf.model.geom_size[board, 2]
    np.testing.assert_allclose(underside - high[2], SHELF_CLEARANCE, atol=1e-9)
    assert run_trial(shelf, top_grasp(shelf, obj), "c0").outcome == "collision"
    # From the side, under the board, the shelf still lets the grasp hold.
    assert run_trial(shelf, _side_grasp(shelf, obj), "c0").outcome == "success"


def test_an_element_named_like_a_gripper_geom_names_the_context():
    gripper_geom = build_scene(load_object("box"), PG70, parse_context("free_float"))
    taken = gripper_geom.model.geom(int(np.flatnonzero(gripper_geom.geom_role == 1)[0])).name
    ctx = Context("clash", elements=(Box(taken, (0.1, 0.1, 0.1), SE3((1.0, 0, 0))),))
    with pytest.raises(SimulationError, match=f"context 'clash': .*{taken}"):
        build_scene(load_object("box"), PG70, ctx)

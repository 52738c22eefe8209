"""Scene building: every built-in object compiles and steps in every context; a gripper that
builds wrongly is named."""

from __future__ import annotations

import dataclasses
import re

import mujoco
import numpy as np
import pytest

from grasplens.errors import ConfigError, SimulationError
from grasplens.grippers import PG70, GripperBuild, ParallelJaw
from grasplens.objects import BUILTIN_OBJECTS, load_object, stable_poses
from grasplens.sim import build_scene, parse_context


@pytest.mark.parametrize("name", BUILTIN_OBJECTS)
@pytest.mark.parametrize("context", ["free_float", "table:0", "table:1"])
def test_builtin_objects_compile_and_rest(name, context):
    obj = load_object(name)
    scene = build_scene(obj, PG70, parse_context(context))
    m, d = scene.model, scene.data
    assert (scene.geom_role == 0).sum() == len(obj.parts)
    assert (scene.geom_role == 2).sum() == (1 if context != "free_float" else 0)
    np.testing.assert_allclose(m.body_mass[scene.object_body], obj.mass)
    mujoco.mj_resetData(m, d)
    q = scene.object_qpos
    d.qpos[q : q + 3] = scene.pose_world_obj.pos
    d.qpos[q + 3 : q + 7] = scene.pose_world_obj.quat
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

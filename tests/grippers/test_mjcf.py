"""User MJCF/URDF grippers through a TOML adapter: TCP alignment, grasps, run.json data, errors."""

from __future__ import annotations

import dataclasses
import hashlib
import json
import re
import warnings
from pathlib import Path

import mujoco
import numpy as np
import pytest

from grasplens.errors import GripperError
from grasplens.geometry import SE3
from grasplens.grippers import PG70
from grasplens.grippers.base import GRIPPER_CONAFFINITY, GRIPPER_CONTYPE, GRIPPER_GROUP
from grasplens.grippers.mjcf import (
    MjcfGripper,
    gripper_from_path,
    load_mjcf_gripper,
    referenced_files,
)
from grasplens.objects import load_object
from grasplens.sim import build_scene, parse_context, run_batch, run_trial

# Two slide fingers on a palm that is offset and turned in the model's world, with a TCP site
# turned again inside the palm: the scene's TCP frame only matches the site if the attachment
# inverts both. A floor, a light and a keyframe in the model's world must not reach the scene.
MODEL = """\
<mujoco model="two_finger">
  <default>
    <default class="pad"><geom condim="4" rgba="0.1 0.1 0.1 1"/></default>
  </default>
  <worldbody>
    <light pos="0 0 1"/>
    <geom name="floor" type="plane" size="1 1 0.1"/>
    <body name="palm" pos="0.1 -0.2 0.3" euler="30 -20 45">
      {freejoint}
      <geom name="palm_box" type="box" size="0.045 0.02 0.01" pos="0 0 -0.01" mass="0.2"/>
      <geom name="palm_visual" type="sphere" size="0.01" contype="0" conaffinity="0"/>
      <site name="tcp" pos="0.004 0.002 0.06" euler="0 0 180"/>
      <site name="marker" pos="0 0 0"/>
      <body name="left_finger">
        <joint name="left_slide" type="slide" axis="-1 0 0" range="0 0.03" damping="20"
               armature="0.1"/>
        <geom class="pad" type="box" size="0.005 0.01 0.015" pos="0.044 0.002 0.06" mass="0.05"/>
      </body>
      <body name="right_finger">
        <joint name="right_slide" type="slide" axis="1 0 0" range="0 0.03" damping="20"
               armature="0.1"/>
        <geom name="right_pad" class="pad" type="box" size="0.005 0.01 0.015"
              pos="-0.036 0.002 0.06" mass="0.05"/>
      </body>
    </body>
  </worldbody>
  <actuator>
    <position name="left_act" joint="left_slide" kp="2000" forcerange="-20 20"/>
    <position name="right_act" joint="right_slide" kp="2000" forcerange="-20 20"/>
    <position name="spare_act" joint="left_slide" kp="1"/>
  </actuator>
  <keyframe><key name="home" qpos="0 0"/></keyframe>
</mujoco>
"""

ADAPTER = """\
name = "two_finger"
tcp_site = "tcp"
fingers = ["left_finger", "right_finger"]
opening_joints = { left_slide = -1.0, right_slide = -1.0 }
opening_offset = 0.07

[preshapes.wide]
open = { left_act = 0.0, right_act = 0.0 }
close = { left_act = 0.03, right_act = 0.03 }

[preshapes.narrow]
open = { left_act = 0.01, right_act = 0.01 }
close = { left_act = 0.03, right_act = 0.03 }
qpos = { left_slide = 0.01, right_slide = 0.01 }
"""

URDF = """\
<robot name="urdf_hand">
  <link name="palm">
    <inertial><mass value="0.2"/><inertia ixx="1e-4" iyy="1e-4" izz="1e-4" ixy="0" ixz="0"
      iyz="0"/></inertial>
    <collision><origin xyz="0 0 -0.07"/><geometry><box size="0.09 0.04 0.02"/></geometry>
    </collision>
  </link>
  <link name="left">
    <inertial><mass value="0.05"/><inertia ixx="1e-5" iyy="1e-5" izz="1e-5" ixy="0" ixz="0"
      iyz="0"/></inertial>
    <collision><origin xyz="0.04 0 0"/><geometry><box size="0.01 0.02 0.03"/></geometry>
    </collision>
  </link>
  <link name="right">
    <inertial><mass value="0.05"/><inertia ixx="1e-5" iyy="1e-5" izz="1e-5" ixy="0" ixz="0"
      iyz="0"/></inertial>
    <collision><origin xyz="-0.04 0 0"/><geometry><box size="0.01 0.02 0.03"/></geometry>
    </collision>
  </link>
  <joint name="left_slide" type="prismatic"><parent link="palm"/><child link="left"/>
    <axis xyz="-1 0 0"/><limit lower="0" upper="0.03" effort="20" velocity="1"/></joint>
  <joint name="right_slide" type="prismatic"><parent link="palm"/><child link="right"/>
    <axis xyz="1 0 0"/><limit lower="0" upper="0.03" effort="20" velocity="1"/></joint>
</robot>
"""

URDF_ADAPTER = """\
fingers = ["left", "right"]

[tcp]
body = "palm"
pos = [0.0, 0.0, 0.0]

[actuators.left_act]
joint = "left_slide"
kp = 2000.0
kv = 20.0
forcerange = [-20.0, 20.0]

[actuators.right_act]
joint = "right_slide"
kp = 2000.0
kv = 20.0
forcerange = [-20.0, 20.0]

[preshapes.default]
open = { left_act = 0.0, right_act = 0.0 }
close = { left_act = 0.03, right_act = 0.03 }
"""

CUBE = "box:0.04x0.04x0.04"


def _write(folder: Path, model: str = MODEL, adapter: str | None = ADAPTER, **fmt) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / "two_finger.xml"
    path.write_text(model.format(**{"freejoint": "", **fmt}))
    if adapter is not None:
        path.with_suffix(".toml").write_text(adapter)
    return path


@pytest.fixture(scope="module")
def xml_path(tmp_path_factory) -> Path:
    return _write(tmp_path_factory.mktemp("gripper"))


@pytest.fixture(scope="module")
def gripper(xml_path) -> MjcfGripper:
    return load_mjcf_gripper(xml_path)


@pytest.fixture(scope="module")
def cube():
    return load_object(CUBE)


@pytest.fixture(scope="module")
def free_scene(cube, gripper):
    return build_scene(cube, gripper, parse_context("free_float"))


def _top_grasp(scene, obj, depth: float = 0.01) -> SE3:
    """TCP pose (object frame) approaching straight down, pad centres ``depth`` below the top."""
    world = scene.pose_world_obj
    verts = world.apply(obj.mesh.vertices)
    lo, hi = verts.min(axis=0), verts.max(axis=0)
    centre = (lo + hi) / 2
    pose_world_tcp = SE3((centre[0], centre[1], hi[2] - depth), (0.0, 1.0, 0.0, 0.0))
    return world.inverse() @ pose_world_tcp


def _error(path: Path, **kw) -> str:
    with pytest.raises(GripperError) as info:
        load_mjcf_gripper(path, **kw)
    return str(info.value)


def _adapter_error(tmp_path: Path, adapter: str, model: str = MODEL, **fmt) -> str:
    return _error(_write(tmp_path, model, adapter, **fmt))


# --- building -----------------------------------------------------------------------------


def test_tcp_site_coincides_with_the_scene_tcp_frame(free_scene):
    m, d = free_scene.model, free_scene.data
    mujoco.mj_resetData(m, d)
    quat = np.array([0.7, 0.3, -0.2, 0.6])
    m.body_pos[free_scene.tcp_body] = [0.05, -0.1, 0.4]
    m.body_quat[free_scene.tcp_body] = quat / np.linalg.norm(quat)
    mujoco.mj_forward(m, d)
    site = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "gripper/tcp")
    np.testing.assert_allclose(d.site_xpos[site], d.xpos[free_scene.tcp_body], atol=1e-12)
    np.testing.assert_allclose(d.site_xmat[site], d.xmat[free_scene.tcp_body], atol=1e-12)
    # The pads sit at ±x of the TCP, 7 cm apart (inner faces) when open.
    rot = d.xmat[free_scene.tcp_body].reshape(3, 3)
    pads = [m.geom(n).id for n in ("gripper/left_finger_geom0", "gripper/right_pad")]
    local = [rot.T @ (d.geom_xpos[g] - d.xpos[free_scene.tcp_body]) for g in pads]
    np.testing.assert_allclose(sorted(p[0] for p in local), [-0.04, 0.04], atol=1e-12)
    np.testing.assert_allclose([p[1:] for p in local], 0.0, atol=1e-12)


def test_attached_geoms_collide_as_gripper_and_the_model_world_is_left_out(free_scene):
    m = free_scene.model
    names = [m.geom(i).name for i in range(m.ngeom)]
    assert "gripper/floor" not in names and m.nlight == 0 and m.nkey == 0
    for name in ("gripper/palm_box", "gripper/left_finger_geom0", "gripper/right_pad"):
        g = m.geom(name)
        assert (g.contype[0], g.conaffinity[0]) == (GRIPPER_CONTYPE, GRIPPER_CONAFFINITY)
        assert g.group[0] == GRIPPER_GROUP
        assert free_scene.geom_role[g.id] == 1
    visual = m.geom("gripper/palm_visual")
    assert (visual.contype[0], visual.conaffinity[0]) == (0, 0)  # stays visual
    for body in ("gripper/palm", "gripper/left_finger", "gripper/right_finger"):
        assert m.body_gravcomp[m.body(body).id] == 1.0
    assert free_scene.n_fingers == 2
    assert free_scene.geom_finger[m.geom("gripper/right_pad").id] == 1


def test_open_and_closed_shapes_follow_the_adapter(gripper):
    assert gripper.preshapes == ("wide", "narrow")
    assert gripper.actuators == ("left_act", "right_act")  # spare_act is not driven
    assert gripper.joints == ("left_slide", "right_slide")
    np.testing.assert_allclose(gripper.open_qpos("wide"), [0.0, 0.0])  # from the servo targets
    np.testing.assert_allclose(gripper.open_qpos("narrow"), [0.01, 0.01])  # from qpos
    np.testing.assert_allclose(gripper.close_ctrl("wide"), [0.03, 0.03])
    np.testing.assert_allclose(gripper.closed_qpos("wide"), [0.03, 0.03])
    assert gripper.opening(gripper.open_qpos("wide")) == pytest.approx(0.07)
    assert gripper.opening(gripper.closed_qpos("wide")) == pytest.approx(0.01)
    with pytest.raises(GripperError, match="no preshape 'c0'"):
        gripper.close_ctrl("c0")


def test_opening_is_nan_without_opening_joints(tmp_path):
    adapter = ADAPTER.replace("opening_joints = { left_slide = -1.0, right_slide = -1.0 }\n", "")
    gripper = load_mjcf_gripper(_write(tmp_path, adapter=adapter))
    assert np.isnan(gripper.opening(np.zeros(2)))


@pytest.mark.parametrize("context", ["free_float", "table:0"])
def test_a_top_grasp_of_a_small_cube_succeeds(cube, gripper, context):
    scene = build_scene(cube, gripper, parse_context(context))
    result = run_trial(scene, _top_grasp(scene, cube), "wide")
    assert result.outcome == "success", result.reason
    assert set(result.contact_finger.tolist()) == {0, 1}
    assert result.finger_opening == pytest.approx(0.04, abs=0.003)  # the cube's width


def test_a_grasp_beside_the_cube_misses(free_scene, cube):
    pose = SE3((0.1, 0.0, 0.01), (0.0, 1.0, 0.0, 0.0))
    assert run_trial(free_scene, pose, "wide").outcome == "failure_missed"


def test_run_batch_records_every_hypothesis(free_scene, cube):
    table = run_batch(free_scene, cube.mesh, cube.name, "wide", 0, np.arange(12))
    assert table.num_rows == 12
    assert set(table.column("gripper").to_pylist()) == {"two_finger"}
    assert "sim_failure" not in table.column("outcome").to_pylist()


def test_urdf_with_tcp_pose_and_adapter_actuators_grasps(tmp_path, cube):
    path = tmp_path / "urdf_hand.urdf"
    path.write_text(URDF)
    path.with_suffix(".toml").write_text(URDF_ADAPTER)
    gripper = load_mjcf_gripper(path)
    assert gripper.name == "urdf_hand"
    scene = build_scene(cube, gripper, parse_context("free_float"))
    result = run_trial(scene, _top_grasp(scene, cube), "default")
    assert result.outcome == "success", result.reason


# --- run.json -----------------------------------------------------------------------------


def test_config_records_absolute_paths_and_hashes(gripper, xml_path):
    config = json.loads(json.dumps(gripper.config()))
    adapter = xml_path.with_suffix(".toml")
    assert config["model_path"] == str(xml_path.resolve())
    assert config["adapter_path"] == str(adapter.resolve())
    assert config["model_sha256"] == hashlib.sha256(xml_path.read_bytes()).hexdigest()
    assert config["adapter_sha256"] == hashlib.sha256(adapter.read_bytes()).hexdigest()
    # A worker rebuilds the same gripper from what run.json recorded.
    assert gripper_from_path(xml_path, **config) == gripper


def test_a_changed_model_refuses_the_recorded_configuration(tmp_path):
    path = _write(tmp_path)
    config = load_mjcf_gripper(path).config()
    path.write_text(path.read_text().replace('kp="2000"', 'kp="3000"'))
    with pytest.raises(GripperError, match="changed since the run was configured"):
        gripper_from_path(path, **config)


def test_gripper_from_path_refuses_parameters(xml_path):
    with pytest.raises(GripperError, match="takes no parameter 'grip_force'"):
        gripper_from_path(xml_path, grip_force=10.0)


def test_frozen(gripper):
    with pytest.raises(dataclasses.FrozenInstanceError):
        gripper.name = "x"  # type: ignore[misc]


# --- errors -------------------------------------------------------------------------------


def test_missing_model_names_the_file(tmp_path):
    message = _error(tmp_path / "nope.xml")
    assert "nope.xml" in message and "not found" in message


def test_unreadable_model_names_the_file(tmp_path):
    path = _write(tmp_path, model="<mujoco><worldbody></mujoco>", adapter=ADAPTER)
    message = _error(path)
    assert str(path) in message and "cannot read gripper model" in message


def test_missing_adapter_says_where_it_looked_and_shows_an_example(tmp_path):
    path = _write(tmp_path, adapter=None)
    message = _error(path)
    assert str(path.with_suffix(".toml")) in message
    assert "tcp_site" in message and "[preshapes.default]" in message
    assert "\n" not in message  # an error is one line


def test_a_model_path_that_is_a_directory_says_so(tmp_path):
    folder = tmp_path / "hand.xml"
    folder.mkdir()
    assert _error(folder) == (
        f"gripper model {str(folder)!r} is a directory, not a file; expected an MJCF or URDF file"
    )


def test_toml_syntax_error_names_the_file_and_line(tmp_path):
    message = _adapter_error(tmp_path, 'tcp_site = "tcp"\nfingers = ["a" "b"]\n')
    assert "two_finger.toml" in message and "line 2" in message


def test_missing_fingers_lists_the_bodies(tmp_path):
    message = _adapter_error(
        tmp_path, ADAPTER.replace('fingers = ["left_finger", "right_finger"]', "")
    )
    assert "lacks fingers" in message and "left_finger, palm, right_finger" in message


def test_missing_tcp_lists_the_sites(tmp_path):
    message = _adapter_error(tmp_path, ADAPTER.replace('tcp_site = "tcp"', ""))
    assert "tcp_site" in message and "marker, tcp" in message


def test_missing_preshapes_shows_an_example(tmp_path):
    message = _adapter_error(tmp_path, ADAPTER.split("[preshapes.wide]")[0])
    assert "lacks [preshapes.<name>]" in message


def test_unknown_adapter_key_lists_the_keys(tmp_path):
    message = _adapter_error(tmp_path, "finger = []\n" + ADAPTER)
    assert "unknown key 'finger'" in message and "fingers" in message


def test_unknown_actuator_lists_the_actuators(tmp_path):
    message = _adapter_error(tmp_path, ADAPTER.replace("close = { left_act", "close = { lft_act"))
    assert "'lft_act'" in message and "left_act, right_act, spare_act" in message


def test_unknown_finger_body_lists_the_bodies(tmp_path):
    message = _adapter_error(tmp_path, ADAPTER.replace('"left_finger",', '"left",'))
    assert "body 'left'" in message and "left_finger, palm, right_finger" in message


def test_unknown_tcp_site_lists_the_sites(tmp_path):
    message = _adapter_error(tmp_path, ADAPTER.replace('tcp_site = "tcp"', 'tcp_site = "tip"'))
    assert "site 'tip'" in message and "marker, tcp" in message


def test_open_table_without_every_closing_actuator_is_refused(tmp_path):
    adapter = ADAPTER.replace(
        "open = { left_act = 0.0, right_act = 0.0 }", "open = { left_act = 0.0 }"
    )
    message = _adapter_error(tmp_path, adapter)
    assert "[preshapes.wide] open" in message and "lacks right_act" in message


def test_free_joint_on_the_model_root_is_refused(tmp_path):
    message = _adapter_error(tmp_path, ADAPTER, freejoint='<freejoint name="float"/>')
    assert "free joint 'float'" in message and "'palm'" in message


def test_runner_simulates_a_user_gripper_end_to_end(xml_path, tmp_path):
    from grasplens.database import summary
    from grasplens.runner import RunConfig, simulate

    config = RunConfig(
        objects=(CUBE,), contexts=("free_float",), hypotheses=40, gripper=str(xml_path)
    )
    stats = simulate(config, tmp_path / "db", workers=1)
    assert stats.done == 40
    table = summary(tmp_path / "db")
    assert table["n"].sum() == 40
    assert set(table["gripper"]) == {"two_finger"}


# --- errors, one per check of the adapter --------------------------------------------------

_NO_SITE = ADAPTER.replace('tcp_site = "tcp"\n', "")
_WIDE_OPEN = "open = { left_act = 0.0, right_act = 0.0 }"
_CLOSE = "close = { left_act = 0.03, right_act = 0.03 }"
_BODIES = "left_finger, palm, right_finger"

# (adapter, the message after "gripper adapter '<adapter>': "; <model> is the model's path)
_TCP = _NO_SITE + '\n[tcp]\nbody = "palm"\npos = POS\nquat = QUAT\n'
_ADDED = ADAPTER + '\n[actuators.extra]\njoint = "left_slide"\n'
ADAPTER_ERRORS = {
    "opening_offset_not_finite": (
        ADAPTER.replace("opening_offset = 0.07", "opening_offset = nan"),
        "opening_offset = nan; expected a finite number",
    ),
    "opening_offset_negative": (
        ADAPTER.replace("opening_offset = 0.07", "opening_offset = -1"),
        "opening_offset = -1; expected an opening from 0 to 1 m (the opening when every "
        "opening joint is 0)",
    ),
    "opening_weight_huge": (
        ADAPTER.replace("left_slide = -1.0", "left_slide = -50.0"),
        "opening_joints left_slide = -50.0; expected a weight from -10 to 10 (m per joint unit)",
    ),
    "tcp_quat_zero": (
        _TCP.replace("POS", "[0.0, 0.0, 0.0]").replace("QUAT", "[0, 0, 0, 0]"),
        "[tcp] quat = [0, 0, 0, 0]; expected a rotation w, x, y, z, not all 0 (e.g. "
        "[1.0, 0.0, 0.0, 0.0], no rotation)",
    ),
    "tcp_quat_not_finite": (
        _TCP.replace("POS", "[0.0, 0.0, 0.0]").replace("QUAT", "[inf, 0, 0, 0]"),
        "[tcp] quat = [inf, 0, 0, 0]; expected a list of 4 finite numbers",
    ),
    "tcp_pos_far_away": (
        _TCP.replace("POS", "[0.0, 2.0, 0.0]").replace("QUAT", "[1, 0, 0, 0]"),
        "[tcp] pos = [0.0, 2.0, 0.0]; expected a point within 1 m of body 'palm' (metres, in "
        "the body's frame)",
    ),
    "added_kp_zero": (
        _ADDED + "kp = 0.0\n",
        "[actuators.extra] kp = 0.0; expected a gain > 0 (N/m or N m/rad)",
    ),
    "added_kv_negative": (
        _ADDED + "kp = 10.0\nkv = -2.0\n",
        "[actuators.extra] kv = -2.0; expected a damping >= 0 (N s/m or N m s/rad)",
    ),
    "added_forcerange_reversed": (
        _ADDED + "kp = 10.0\nforcerange = [5.0, -5.0]\n",
        "[actuators.extra] forcerange = [5.0, -5.0]; expected [low, high] with low < high",
    ),
    "added_ctrlrange_empty": (
        _ADDED + "kp = 10.0\nctrlrange = [0.01, 0.01]\n",
        "[actuators.extra] ctrlrange = [0.01, 0.01]; expected [low, high] with low < high",
    ),
    "tcp_pos_of_two_numbers": (
        _NO_SITE + '\n[tcp]\nbody = "palm"\npos = [0.0, 0.0]\n',
        "[tcp] pos = [0.0, 0.0]; expected a list of 3 numbers",
    ),
    "fingers_not_a_list": (
        ADAPTER.replace('fingers = ["left_finger", "right_finger"]', 'fingers = "left_finger"'),
        "fingers = 'left_finger'; expected a non-empty list of names",
    ),
    "open_not_a_table": (
        ADAPTER.replace(_WIDE_OPEN, "open = 0.0"),
        "[preshapes.wide] open = 0.0; expected a table",
    ),
    "tcp_site_not_a_name": (
        ADAPTER.replace('tcp_site = "tcp"', "tcp_site = 3"),
        "tcp_site = 3; expected a site name",
    ),
    "tcp_without_body": (
        _NO_SITE + "\n[tcp]\npos = [0.0, 0.0, 0.1]\n",
        f"[tcp] lacks body; its bodies are: {_BODIES}",
    ),
    "tcp_unknown_body": (
        _NO_SITE + '\n[tcp]\nbody = "hand"\n',
        f"[tcp] body names body 'hand', which model <model> lacks; its bodies are: {_BODIES}",
    ),
    "tcp_body_a_list": (
        _NO_SITE + '\n[tcp]\nbody = ["palm"]\n',
        f"[tcp] body names body ['palm'], which model <model> lacks; its bodies are: {_BODIES}",
    ),
    "added_actuator_name_taken": (
        ADAPTER + '\n[actuators.left_act]\njoint = "left_slide"\nkp = 100.0\n',
        "[actuators.left_act]: the model already has an actuator 'left_act'; give the added one "
        "another name",
    ),
    "added_actuator_without_kp": (
        ADAPTER + '\n[actuators.thumb_act]\njoint = "left_slide"\n',
        '[actuators.thumb_act] lacks kp; expected joint = "<joint>" and kp = <gain>',
    ),
    "added_actuator_unknown_joint": (
        ADAPTER + '\n[actuators.thumb_act]\njoint = "thumb"\nkp = 100.0\n',
        "[actuators.thumb_act] joint names joint 'thumb', which model <model> lacks; its joints "
        "are: left_slide, right_slide",
    ),
    "added_actuator_joint_a_list": (
        ADAPTER + '\n[actuators.thumb_act]\njoint = ["left_slide"]\nkp = 100.0\n',
        "[actuators.thumb_act] joint names joint ['left_slide'], which model <model> lacks",
    ),
    "fingers_sharing_bodies": (
        ADAPTER.replace('["left_finger", "right_finger"]', '["palm", "left_finger"]'),
        "fingers 'palm' and 'left_finger' share bodies; list each finger's root body once",
    ),
    "first_preshape_without_close": (
        ADAPTER.replace(_CLOSE + "\n", "", 1),
        "[preshapes.wide] lacks close = { actuator = ctrl, ... }",
    ),
    "first_close_empty": (
        ADAPTER.replace(_CLOSE, "close = {}", 1),
        "[preshapes.wide] close names no actuator; expected { actuator = ctrl, ... } for the "
        "actuators that close the hand",
    ),
    "later_preshape_without_open": (
        ADAPTER.replace("open = { left_act = 0.01, right_act = 0.01 }\n", ""),
        "[preshapes.narrow] lacks open = { left_act, right_act }",
    ),
    "open_names_an_unknown_actuator": (
        ADAPTER.replace(_WIDE_OPEN, _WIDE_OPEN.replace(" }", ", thumb_act = 0.0 }")),
        "[preshapes.wide] open names actuator 'thumb_act', which model <model> lacks; its "
        "actuators are: left_act, right_act, spare_act",
    ),
    "qpos_names_an_unknown_joint": (
        ADAPTER.replace("qpos = { left_slide = 0.01, right_slide = 0.01 }", "qpos = { left = 0 }"),
        "[preshapes.narrow] qpos names gripper joint 'left', which model <model> lacks; its "
        "gripper joints are: left_slide, right_slide",
    ),
    "opening_joints_name_an_unknown_joint": (
        ADAPTER.replace(
            "opening_joints = { left_slide = -1.0, right_slide = -1.0 }",
            'opening_joints = ["left", "right_slide"]',
        ),
        "opening_joints names gripper joint 'left', which model <model> lacks; its gripper "
        "joints are: left_slide, right_slide",
    ),
    "empty_name": (
        ADAPTER.replace('name = "two_finger"', 'name = ""'),
        "name = ''; expected a non-empty string",
    ),
}


def _adapter_message(path: Path, message: str) -> str:
    """The regex of an error in the adapter of the model at ``path``: its file, then ``message``."""
    model = path.resolve()
    text = message.replace("<model>", repr(str(model)))
    return re.escape(f"gripper adapter {str(model.with_suffix('.toml'))!r}: {text}")


@pytest.mark.parametrize("case", ADAPTER_ERRORS)
def test_an_invalid_adapter_entry_is_named_with_what_was_expected(tmp_path, case):
    adapter, message = ADAPTER_ERRORS[case]
    path = _write(tmp_path, adapter=adapter)
    with pytest.raises(GripperError, match=_adapter_message(path, message)):
        load_mjcf_gripper(path)


_MARKER = '<site name="marker" pos="0 0 0"/>'
MODEL_ERRORS = {
    "finger_without_geoms": (
        MODEL.replace(_MARKER, _MARKER + '\n      <body name="bare" pos="0 0 0.05"/>'),
        ADAPTER.replace('"right_finger"]', '"right_finger", "bare"]'),
        "finger 'bare' has no geoms; a finger must be able to touch",
    ),
    "ball_joint_in_a_finger": (
        MODEL.replace(
            '<body name="left_finger">',
            '<body name="left_finger">\n<joint name="swivel" type="ball"/>',
        ),
        ADAPTER,
        "gripper joint 'swivel' is a mjJNT_BALL; expected hinge or slide joints only",
    ),
}


@pytest.mark.parametrize("case", MODEL_ERRORS)
def test_an_adapter_that_does_not_fit_the_model_is_refused(tmp_path, case):
    model, adapter, message = MODEL_ERRORS[case]
    path = _write(tmp_path, model, adapter)
    with pytest.raises(GripperError, match=_adapter_message(path, message)):
        load_mjcf_gripper(path)


def test_a_model_that_does_not_compile_names_the_file_and_the_compiler_error(tmp_path):
    path = _write(tmp_path, MODEL.replace('joint="right_slide" kp', 'joint="rght" kp'))
    expected = re.escape(f"cannot compile gripper model {str(path.resolve())!r}: ") + ".*'rght'"
    with pytest.raises(GripperError, match=expected) as info:
        load_mjcf_gripper(path)
    assert "\n" not in str(info.value)  # MuJoCo's lines joined: an error is one line


def test_an_adapter_that_is_not_utf8_names_the_file(tmp_path):
    path = _write(tmp_path)
    adapter = path.with_suffix(".toml")
    adapter.write_bytes(ADAPTER.replace("two_finger", "two_f\xefnger").encode("latin-1"))
    expected = (
        re.escape(f"cannot read gripper adapter {str(adapter.resolve())!r}: ")
        + ".*utf-8.*"
        + re.escape("; expected a UTF-8 TOML file")
    )
    with pytest.raises(GripperError, match=expected):
        load_mjcf_gripper(path)


# --- errors after loading ------------------------------------------------------------------


def test_building_after_the_model_changed_asks_to_load_it_again(tmp_path, cube):
    path = _write(tmp_path)
    gripper = load_mjcf_gripper(path)
    path.write_text(path.read_text().replace('kp="2000"', 'kp="3000"'))
    expected = re.escape(f"gripper model {str(path.resolve())!r} changed after it was loaded; load")
    with pytest.raises(GripperError, match=expected):
        build_scene(cube, gripper, parse_context("free_float"))


def test_building_after_the_model_was_deleted_names_the_file(tmp_path, cube):
    path = _write(tmp_path)
    gripper = load_mjcf_gripper(path)
    path.unlink()
    expected = re.escape(f"cannot read gripper file {str(path.resolve())!r}: ") + ".*No such file"
    with pytest.raises(GripperError, match=expected):
        build_scene(cube, gripper, parse_context("free_float"))


def test_building_on_a_body_of_another_spec_is_refused(gripper, xml_path):
    other = mujoco.MjSpec()
    expected = re.escape(f"cannot attach gripper model {str(xml_path.resolve())!r} to the scene: ")
    with pytest.raises(GripperError, match=expected + ".*spec"):
        gripper.build(mujoco.MjSpec(), other.worldbody)


def test_a_recorded_model_path_elsewhere_is_refused(tmp_path):
    recorded = load_mjcf_gripper(_write(tmp_path / "a")).config()
    copy = _write(tmp_path / "b")  # the same files in another folder: the hashes match
    expected = re.escape(
        f"gripper model {str(copy)!r} resolves to {str(copy.resolve())!r}, but the run recorded "
        f"{recorded['model_path']!r}; run from the same folder"
    )
    with pytest.raises(GripperError, match=expected):
        gripper_from_path(copy, **recorded)


def test_a_recorded_name_other_than_the_adapters_is_refused(gripper, xml_path):
    config = {**gripper.config(), "name": "other_hand"}
    expected = re.escape(
        f"gripper model {str(xml_path.resolve())!r} is named 'two_finger' by its adapter, but the "
        "run recorded 'other_hand'; restore"
    )
    with pytest.raises(GripperError, match=expected):
        gripper_from_path(xml_path, **config)


def test_a_model_with_its_own_options_builds_with_the_scenes_and_no_warning(
    tmp_path, cube, monkeypatch
):
    # Models made to be simulated alone often set these; the scene's must win, silently (MuJoCo
    # would warn at every scene built and append to MUJOCO_LOG.TXT in the working folder).
    own = (
        '<option timestep="0.0005" integrator="RK4" gravity="0 0 -1" o_solref="0.1 2"/>\n'
        '  <size memory="10M" nuserdata="3"/>\n  <default>'
    )
    path = _write(tmp_path / "model", MODEL.replace("<default>", own, 1))
    gripper = load_mjcf_gripper(path)
    monkeypatch.chdir(tmp_path)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        scene = build_scene(cube, gripper, parse_context("table:0"))
    reference = build_scene(cube, PG70, parse_context("table:0"))
    assert scene.model.opt.timestep == reference.model.opt.timestep
    assert scene.model.opt.integrator == reference.model.opt.integrator
    np.testing.assert_array_equal(scene.model.opt.gravity, reference.model.opt.gravity)
    assert scene.model.nuserdata == reference.model.nuserdata
    assert not (tmp_path / "MUJOCO_LOG.TXT").exists()


# --- every file the model references --------------------------------------------------------

# The right pad is a mesh declared in an included file: with meshdir="meshes" MuJoCo reads
# meshes/pad.stl (the include's own folder only if meshes/ lacks it).
PADS = '<mujoco><asset><mesh name="pad" file="pad.stl"/></asset></mujoco>'
MESH_MODEL = MODEL.replace(
    "  <default>",
    '  <compiler meshdir="meshes"/>\n  <include file="parts/pads.xml"/>\n  <default>',
    1,
).replace(
    '<geom name="right_pad" class="pad" type="box" size="0.005 0.01 0.015"',
    '<geom name="right_pad" class="pad" type="mesh" mesh="pad"',
)
PAD_SIZE = (0.01, 0.02, 0.03)  # m, the box geom's full size


def _box_stl(path: Path, size=PAD_SIZE) -> Path:
    import trimesh

    path.parent.mkdir(parents=True, exist_ok=True)
    trimesh.creation.box(extents=size).export(path)
    return path


def _write_mesh_model(folder: Path, pads: str = PADS, mesh: str | None = "meshes/pad.stl") -> Path:
    path = _write(folder, MESH_MODEL)
    (folder / "parts").mkdir(exist_ok=True)
    (folder / "parts" / "pads.xml").write_text(pads)
    if mesh is not None:
        _box_stl(folder / mesh)
    return path


def _sha(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def test_a_model_with_an_include_and_a_mesh_records_every_file_and_grasps(tmp_path, cube):
    path = _write_mesh_model(tmp_path)
    gripper = load_mjcf_gripper(path)
    config = json.loads(json.dumps(gripper.config()))
    assert config["files"] == {
        "meshes/pad.stl": _sha(tmp_path / "meshes" / "pad.stl"),
        "parts/pads.xml": _sha(tmp_path / "parts" / "pads.xml"),
    }
    scene = build_scene(cube, gripper, parse_context("table:0"))
    pad = scene.model.geom("gripper/right_pad")
    assert pad.type[0] == mujoco.mjtGeom.mjGEOM_MESH
    result = run_trial(scene, _top_grasp(scene, cube), "wide")
    assert result.outcome == "success", result.reason
    assert result.finger_opening == pytest.approx(0.04, abs=0.003)  # the mesh pad touches too


class _Counter:
    """Wraps a function of grasplens.grippers.mjcf and counts its calls (it still runs)."""

    def __init__(self, monkeypatch, name: str) -> None:
        from grasplens.grippers import mjcf

        self.calls, original = 0, getattr(mjcf, name)

        def counted(*args, **kwargs):
            self.calls += 1
            return original(*args, **kwargs)

        monkeypatch.setattr(mjcf, name, counted)


def test_loading_again_rehashes_but_compiles_once_and_an_edited_mesh_is_noticed(
    tmp_path, cube, monkeypatch
):
    from grasplens.grippers import get_gripper

    compiles = _Counter(monkeypatch, "_resolve")  # parses the model and the adapter, compiles
    parses = _Counter(monkeypatch, "_load_spec")
    path = _write_mesh_model(tmp_path)
    first = get_gripper(str(path))
    config = first.config()
    recorded = {k: v for k, v in config.items() if k != "name"}  # as RunConfig.from_dict passes
    again = get_gripper(str(path), **recorded)  # as a resumed run asks for it
    assert again == first and again is first  # the cached, immutable gripper
    assert (compiles.calls, parses.calls) == (1, 1)
    scenes = [build_scene(cube, again, parse_context("free_float")) for _ in range(2)]
    assert parses.calls == 1  # scenes attach copies of the prepared spec, no file is parsed
    assert scenes[0].model.ngeom == scenes[1].model.ngeom  # attaching changed no shared spec
    assert scenes[1].model.geom("gripper/right_pad").type[0] == mujoco.mjtGeom.mjGEOM_MESH

    mesh = tmp_path / "meshes" / "pad.stl"
    old, new = config["files"]["meshes/pad.stl"], _sha(_box_stl(mesh, (0.012, 0.02, 0.03)))
    edited = get_gripper(str(path))
    assert edited.config()["files"]["meshes/pad.stl"] == new != old
    assert compiles.calls == 2  # new hashes: compiled again
    expected = re.escape(
        f"user gripper file 'meshes/pad.stl' (in {str(tmp_path.resolve())!r}) changed since the "
        f"run started (sha256 {old[:12]}... recorded, {new[:12]}... now); restore the file or "
        "simulate into a new database"
    )
    with pytest.raises(GripperError, match=expected):
        get_gripper(str(path), **recorded)


def test_a_gripper_unpickled_in_a_fresh_process_parses_its_model_once(tmp_path, cube, monkeypatch):
    import pickle

    from grasplens.grippers import mjcf

    gripper = load_mjcf_gripper(_write_mesh_model(tmp_path))
    monkeypatch.setattr(mjcf, "_CACHE", mjcf._LoadCache(size=16))  # a worker's empty cache
    parses = _Counter(monkeypatch, "_load_spec")
    copy = pickle.loads(pickle.dumps(gripper))
    scenes = [build_scene(cube, copy, parse_context("free_float")) for _ in range(2)]
    assert parses.calls == 1
    assert scenes[0].model.ngeom == scenes[1].model.ngeom
    result = run_trial(scenes[1], _top_grasp(scenes[1], cube), "wide")
    assert result.outcome == "success", result.reason


def test_the_cache_keeps_the_most_recent_grippers(gripper):
    from grasplens.grippers import mjcf

    cache = mjcf._LoadCache(size=2)
    spec = mujoco.MjSpec()
    for key in ("a", "b", "a", "c"):  # "a" used again, so "b" is the least recent
        if cache.get((key,)) is None:
            cache.put((key,), mjcf._Loaded(gripper, spec))
    assert [cache.get((k,)) is not None for k in "abc"] == [True, False, True]
    assert cache.spec_copy(("a",)) is not spec  # handed out as a copy


def test_a_deleted_mesh_is_refused_on_resume(tmp_path):
    path = _write_mesh_model(tmp_path)
    config = load_mjcf_gripper(path).config()
    (tmp_path / "meshes" / "pad.stl").unlink()
    expected = re.escape(
        f"user gripper file 'meshes/pad.stl' (in {str(tmp_path.resolve())!r}) disappeared since "
        f"the run started (sha256 {config['files']['meshes/pad.stl'][:12]}... recorded); restore"
    )
    with pytest.raises(GripperError, match=expected):
        gripper_from_path(path, **config)


def test_a_new_file_that_mujoco_now_reads_instead_is_refused_on_resume(tmp_path):
    # Without meshdir the include's mesh is read beside the include, unless the model's folder
    # has one of that name: adding it there changes the geometry without touching any XML.
    path = _write(tmp_path, MESH_MODEL.replace('  <compiler meshdir="meshes"/>\n', ""))
    (tmp_path / "parts").mkdir()
    (tmp_path / "parts" / "pads.xml").write_text(PADS)
    _box_stl(tmp_path / "parts" / "pad.stl")
    config = load_mjcf_gripper(path).config()
    assert set(config["files"]) == {"parts/pad.stl", "parts/pads.xml"}
    _box_stl(tmp_path / "pad.stl", (0.012, 0.02, 0.03))
    assert set(load_mjcf_gripper(path).config()["files"]) == {"pad.stl", "parts/pads.xml"}
    expected = re.escape(
        f"user gripper model {str(path.resolve())!r} no longer reads 'parts/pad.stl', which it "
        "read when the run started (it reads pad.stl, parts/pads.xml now); restore the files"
    )
    with pytest.raises(GripperError, match=expected):
        gripper_from_path(path, **config)


def test_a_file_the_run_did_not_record_is_refused_on_resume(tmp_path):
    path = _write_mesh_model(tmp_path)
    config = load_mjcf_gripper(path).config()
    del config["files"]["meshes/pad.stl"]  # a run.json written before the mesh was read
    expected = re.escape(
        f"user gripper model {str(path.resolve())!r} reads 'meshes/pad.stl', which the run did "
        "not record when it started (it recorded parts/pads.xml); restore the files"
    )
    with pytest.raises(GripperError, match=expected):
        gripper_from_path(path, **config)


def _mujoco_error(path: Path) -> str:
    with pytest.raises(ValueError) as info:
        mujoco.MjSpec.from_file(str(path)).compile()
    return str(info.value)


@pytest.mark.parametrize(
    ("kind", "value", "where", "reads", "mujoco_names"),
    [
        # meshes/ lacks it, so MuJoCo falls back to the include's folder, and fails there
        ("mesh file", "pad.stl", " in 'parts/pads.xml'", "parts/pad.stl", "<abs>/parts/pad.stl"),
        ("include file", "parts/pads.xml", "", "parts/pads.xml", "'parts/pads.xml'"),
    ],
)
def test_a_referenced_file_that_does_not_exist_is_named_before_mujoco(
    tmp_path, kind, value, where, reads, mujoco_names
):
    path = _write_mesh_model(tmp_path, mesh=None)
    if kind == "include file":
        (tmp_path / "parts" / "pads.xml").unlink()
    model, missing = path.resolve(), str(tmp_path.resolve() / reads)
    # MuJoCo fails on opening exactly the file the message names.
    assert mujoco_names.replace("<abs>", str(tmp_path.resolve())) in _mujoco_error(model)
    expected = re.escape(
        f"gripper model {str(model)!r} references {kind} {value!r}{where}, which does not exist: "
        f"MuJoCo would read {missing!r} and fail to compile the model; add the file there or "
        "correct the path"
    )
    with pytest.raises(GripperError, match=expected + "$"):
        load_mjcf_gripper(path)


@pytest.mark.parametrize("nested", [False, True])
def test_an_included_file_that_is_not_xml_is_named(tmp_path, nested):
    broken = "<mujoco><asset></mujoco>"
    if nested:  # parts/pads.xml includes parts/broken.xml (found beside it)
        path = _write_mesh_model(
            tmp_path, PADS.replace("</mujoco>", '<include file="broken.xml"/></mujoco>')
        )
        (tmp_path / "parts" / "broken.xml").write_text(broken)
        name, named_in = "parts/broken.xml", " (named in 'parts/pads.xml')"
    else:
        path = _write_mesh_model(tmp_path, broken)
        name, named_in = "parts/pads.xml", ""
    expected = (
        re.escape(f"cannot read gripper file {name!r} of model {str(path.resolve())!r}{named_in}: ")
        + "mismatched tag.*"
        + re.escape("; expected an XML file")
    )
    with pytest.raises(GripperError, match=expected):
        load_mjcf_gripper(path)


def test_a_model_mujoco_cannot_parse_names_the_file_and_the_parser_error(tmp_path):
    path = _write(tmp_path, MODEL.replace("<worldbody>", "<worldbody><bogus/>", 1))
    expected = (
        "(?s)" + re.escape(f"cannot read gripper model {str(path.resolve())!r}: ") + ".*bogus"
    )
    with pytest.raises(GripperError, match=expected):
        load_mjcf_gripper(path)


def test_building_after_a_referenced_file_changed_asks_to_load_it_again(tmp_path, cube):
    path = _write_mesh_model(tmp_path)
    gripper = load_mjcf_gripper(path)
    _box_stl(tmp_path / "meshes" / "pad.stl", (0.012, 0.02, 0.03))
    expected = re.escape(
        f"gripper file 'meshes/pad.stl' of model {str(path.resolve())!r} changed after the model "
        "was loaded; load it again"
    )
    with pytest.raises(GripperError, match=expected):
        build_scene(cube, gripper, parse_context("free_float"))


def test_a_self_including_file_ends_in_a_clean_error(tmp_path):
    path = _write_mesh_model(
        tmp_path, PADS.replace("</mujoco>", '<include file="pads.xml"/></mujoco>')
    )
    assert list(referenced_files(path)) == ["parts/pads.xml", "meshes/pad.stl"]
    with pytest.raises(GripperError, match="already included"):  # MuJoCo's own refusal
        load_mjcf_gripper(path)


def test_a_deeply_nested_model_is_read_without_exhausting_the_stack(tmp_path):
    depth = 5000
    path = tmp_path / "deep.xml"
    path.write_text(
        "<mujoco><worldbody>" + "<body>" * depth + "</body>" * depth + "</worldbody></mujoco>"
    )
    assert referenced_files(path) == {}


# --- the files found are the files MuJoCo reads ------------------------------------------------


def _hfield(path: Path, n: int) -> None:
    """MuJoCo's own height field format: int32 nrow, ncol, then nrow * ncol float32."""
    path.write_bytes(np.array([n, n], np.int32).tobytes() + np.zeros(n * n, np.float32).tobytes())


def _png(path: Path, n: int) -> None:
    from PIL import Image  # Pillow comes with matplotlib

    Image.fromarray(np.full((n, n, 3), 128, np.uint8)).save(path)


def _mesh_body(mesh: str = "f") -> str:
    return f'<worldbody><body name="b"><geom type="mesh" mesh="{mesh}"/></body></worldbody>'


_F = '<asset><mesh name="f" file="f.stl"/></asset>'
_INC = '<include file="parts/a.xml"/>'
_A = f"<mujoco>{_F}</mujoco>"
_HF = '<asset><hfield name="h" file="h.bin" size="1 1 0.1 0.1"/></asset>'
_HF_BODY = '<worldbody><geom type="hfield" hfield="h"/></worldbody>'
_TEX = '<asset><texture name="t" type="2d" file="t.png"/><material name="m" texture="t"/></asset>'
_TEX_BODY = '<worldbody><geom type="box" size="0.1 0.1 0.1" material="m"/></worldbody>'
_SUB = f"<mujoco>{_F}{_mesh_body()}</mujoco>"

# name -> (files: path -> XML text, or the size of the asset written there; the model's path;
# the path of the asset MuJoCo must read; every other path the model references). Each layout
# has a decoy of the same name where a wrong rule would look.
LAYOUTS = {
    "meshdir": (
        {"g.xml": f'<mujoco><compiler meshdir="meshes"/>{_F}{_mesh_body()}</mujoco>',
         "meshes/f.stl": 1, "f.stl": 2},
        "g.xml", "meshes/f.stl", (),
    ),
    "meshdir_wins_over_assetdir": (
        {"g.xml": f'<mujoco><compiler assetdir="a" meshdir="m"/>{_F}{_mesh_body()}</mujoco>',
         "m/f.stl": 1, "a/f.stl": 2},
        "g.xml", "m/f.stl", (),
    ),
    "a_later_assetdir_overrides_meshdir": (
        {"g.xml": f'<mujoco><compiler meshdir="m"/><compiler assetdir="a"/>{_F}{_mesh_body()}'
                  "</mujoco>", "m/f.stl": 2, "a/f.stl": 1},
        "g.xml", "a/f.stl", (),
    ),
    "meshdir_set_in_an_include_is_the_models": (
        {"g.xml": f"<mujoco>{_INC}{_F}{_mesh_body()}</mujoco>",
         "parts/a.xml": '<mujoco><compiler meshdir="meshes"/></mujoco>',
         "meshes/f.stl": 1, "parts/meshes/f.stl": 2},
        "g.xml", "meshes/f.stl", ("parts/a.xml",),
    ),
    "an_included_mesh_is_looked_for_in_the_model_folder_first": (
        {"g.xml": f"<mujoco>{_INC}{_mesh_body()}</mujoco>", "parts/a.xml": _A,
         "f.stl": 1, "parts/f.stl": 2},
        "g.xml", "f.stl", ("parts/a.xml",),
    ),
    "then_beside_its_include_without_meshdir": (
        {"g.xml": f'<mujoco><compiler meshdir="m"/>{_INC}{_mesh_body()}</mujoco>',
         "parts/a.xml": _A, "parts/f.stl": 1, "parts/m/f.stl": 2},
        "g.xml", "parts/f.stl", ("parts/a.xml",),
    ),
    "a_nested_include_is_relative_to_its_includer": (
        {"g.xml": f"<mujoco>{_INC}{_mesh_body()}</mujoco>",
         "parts/a.xml": '<mujoco><include file="sub/b.xml"/></mujoco>',
         "parts/sub/b.xml": _A, "parts/sub/f.stl": 1, "parts/f.stl": 2},
        "g.xml", "parts/sub/f.stl", ("parts/a.xml", "parts/sub/b.xml"),
    ),
    "unless_the_model_folder_has_it": (
        {"g.xml": f"<mujoco>{_INC}{_mesh_body()}</mujoco>",
         "parts/a.xml": '<mujoco><include file="b.xml"/></mujoco>',
         "b.xml": _A, "parts/b.xml": "<mujoco><bogus/></mujoco>", "f.stl": 1},
        "g.xml", "f.stl", ("parts/a.xml", "b.xml"),
    ),
    "strippath": (
        {"g.xml": f'<mujoco><compiler strippath="true" meshdir="m"/>'
                  f'{_F.replace("f.stl", "some/where/f.stl")}{_mesh_body()}</mujoco>',
         "m/f.stl": 1, "m/some/where/f.stl": 2},
        "g.xml", "m/f.stl", (),
    ),
    "a_meshdir_outside_the_model_folder": (
        {"sub/g.xml": f'<mujoco><compiler meshdir="../m"/>{_F}{_mesh_body()}</mujoco>',
         "m/f.stl": 1, "sub/m/f.stl": 2},
        "sub/g.xml", "../m/f.stl", (),
    ),
    "a_model_asset_is_a_model_in_its_own_folder": (
        {"g.xml": '<mujoco><asset><model name="s" file="sub/s.xml"/></asset><worldbody>'
                  '<body name="x"><attach model="s" body="b" prefix="s-"/></body></worldbody>'
                  "</mujoco>", "sub/s.xml": _SUB, "sub/f.stl": 1, "f.stl": 2},
        "g.xml", "sub/f.stl", ("sub/s.xml",),
    ),
    "a_height_field_is_looked_for_in_assetdir_and_read_from_meshdir": (
        {"g.xml": f'<mujoco><compiler meshdir="m"/>{_HF}{_HF_BODY}</mujoco>',
         "h.bin": 2, "m/h.bin": 1},
        "g.xml", "m/h.bin", (),
    ),
    "a_texture_in_texturedir": (
        {"g.xml": f'<mujoco><compiler texturedir="t" meshdir="m"/>{_TEX}{_TEX_BODY}</mujoco>',
         "t/t.png": 1, "m/t.png": 2},
        "g.xml", "t/t.png", (),
    ),
    "a_urdf_mesh_relative_to_the_urdf": (
        {"r.urdf": URDF.replace('<box size="0.09 0.04 0.02"/>', '<mesh filename="meshes/f.stl"/>'),
         "meshes/f.stl": 1, "f.stl": 2},
        "r.urdf", "meshes/f.stl", (),
    ),
    "a_urdf_with_strippath_and_meshdir": (
        {"r.urdf": URDF.replace(
            '<box size="0.09 0.04 0.02"/>', '<mesh filename="package://hand/meshes/f.stl"/>'
        ).replace(
            "<link", '<mujoco><compiler strippath="true" meshdir="m"/></mujoco><link', 1
        ), "m/f.stl": 1, "meshes/f.stl": 2},
        "r.urdf", "m/f.stl", (),
    ),
}  # fmt: skip


def _asset_size(m: mujoco.MjModel) -> int:
    """The size of the one asset a layout compiles to (as _write_layout wrote it)."""
    if m.nhfield:
        return int(m.hfield_nrow[0]) // 4
    if m.ntex:
        return int(m.tex_height[0]) // 4
    return round(float(np.ptp(m.mesh_vert[:, 0])) / 0.01)


def _write_layout(root: Path, files: dict) -> None:
    for rel, content in files.items():
        path = root / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        if isinstance(content, str):
            path.write_text(content)
        elif path.suffix == ".bin":
            _hfield(path, 4 * content)
        elif path.suffix == ".png":
            _png(path, 4 * content)
        else:
            _box_stl(path, (0.01 * content,) * 3)


@pytest.mark.parametrize("layout", LAYOUTS)
def test_the_files_found_are_the_files_mujoco_reads(tmp_path, layout):
    files, model, asset, others = LAYOUTS[layout]
    _write_layout(tmp_path, files)
    m = mujoco.MjSpec.from_file(str(tmp_path / model)).compile()
    assert _asset_size(m) == files[asset.replace("../", "")] == 1  # MuJoCo read that file
    found = referenced_files(tmp_path / model)
    assert set(found) == {asset, *others}
    assert found[asset] == (tmp_path / model).resolve().parent.joinpath(asset).resolve()


def test_urdf_visual_meshes_are_referenced_only_when_the_model_keeps_them(tmp_path):
    visual = '<visual><geometry><mesh filename="v.stl"/></geometry></visual><collision>'
    urdf = URDF.replace("<collision>", visual, 1)
    path = tmp_path / "urdf_hand.urdf"
    path.write_text(urdf)
    path.with_suffix(".toml").write_text(URDF_ADAPTER)
    assert referenced_files(path) == {}  # MuJoCo discards a URDF's visuals, unread
    assert load_mjcf_gripper(path).config()["files"] == {}
    kept = urdf.replace("<link", '<mujoco><compiler discardvisual="false"/></mujoco><link', 1)
    path.write_text(kept)
    assert list(referenced_files(path)) == ["v.stl"]
    assert "v.stl" in _mujoco_error(path)


def test_a_package_uri_in_a_urdf_is_named_with_the_fix(tmp_path):
    path = tmp_path / "urdf_hand.urdf"
    uri = "package://hand/meshes/palm.stl"
    path.write_text(URDF.replace('<box size="0.09 0.04 0.02"/>', f'<mesh filename="{uri}"/>'))
    path.with_suffix(".toml").write_text(URDF_ADAPTER)
    _box_stl(tmp_path / "meshes" / "palm.stl", (0.09, 0.04, 0.02))
    expected = re.escape(
        f"references mesh file {uri!r}, which does not exist: MuJoCo would read "
        f"{str(tmp_path.resolve() / 'package:' / 'hand' / 'meshes' / 'palm.stl')!r} and fail to "
        "compile the model; add the file there or correct the path; MuJoCo does not resolve URIs "
        "such as package://: write the path relative to the model, or set <mujoco><compiler "
        'strippath="true" meshdir="<folder of the meshes>"/></mujoco> in the URDF'
    )
    with pytest.raises(GripperError, match=expected + "$"):
        load_mjcf_gripper(path)
    # The fix the message gives loads the hand.
    fixed = path.read_text().replace(
        "<link", '<mujoco><compiler strippath="true" meshdir="meshes"/></mujoco><link', 1
    )
    path.write_text(fixed)
    files = load_mjcf_gripper(path).config()["files"]
    assert files == {"meshes/palm.stl": _sha(tmp_path / "meshes" / "palm.stl")}

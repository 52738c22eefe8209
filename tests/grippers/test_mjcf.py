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
from grasplens.grippers.mjcf import MjcfGripper, gripper_from_path, load_mjcf_gripper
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
        gripper.open_ctrl("c0")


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
ADAPTER_ERRORS = {
    "opening_offset_not_finite": (
        ADAPTER.replace("opening_offset = 0.07", "opening_offset = nan"),
        "opening_offset = nan; expected a finite number",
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
    with pytest.raises(GripperError, match=expected):
        load_mjcf_gripper(path)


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

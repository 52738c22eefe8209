"""Bad inputs of ``grasplens simulate`` and ``grasplens sweep``: every option's bad value, bad
object names and specs, bad mesh files, context files and gripper adapters. Each is refused in
one ``error:`` line naming the value, before the output folder is created."""

from __future__ import annotations

import pytest

from tests.bad_inputs.catalogue import SHARED, Case, assert_refused

OUT = "{tmp}/o"
YCB = "{shared}/data/ycb"  # three YCB objects, outside the repository

# A closed 4 cm cube, the smallest valid mesh file.
CUBE_OBJ = """\
v 0 0 0
v 0.04 0 0
v 0.04 0.04 0
v 0 0.04 0
v 0 0 0.04
v 0.04 0 0.04
v 0.04 0.04 0.04
v 0 0.04 0.04
f 1 3 2
f 1 4 3
f 5 6 7
f 5 7 8
f 1 2 6
f 1 6 5
f 2 3 7
f 2 7 6
f 3 4 8
f 3 8 7
f 4 1 5
f 4 5 8
"""

# A two-finger gripper model and its adapter (the smallest user gripper), and variants of the
# adapter with one bad value each.
GRIPPER_XML = """\
<mujoco model="two_finger">
  <worldbody>
    <body name="palm">
      <geom name="palm_box" type="box" size="0.045 0.02 0.01" pos="0 0 -0.01" mass="0.2"/>
      <site name="tcp" pos="0 0 0.06"/>
      <body name="left_finger">
        <joint name="left_slide" type="slide" axis="-1 0 0" range="0 0.03" damping="20"/>
        <geom type="box" size="0.005 0.01 0.015" pos="0.04 0 0.06" mass="0.05"/>
      </body>
      <body name="right_finger">
        <joint name="right_slide" type="slide" axis="1 0 0" range="0 0.03" damping="20"/>
        <geom type="box" size="0.005 0.01 0.015" pos="-0.04 0 0.06" mass="0.05"/>
      </body>
    </body>
  </worldbody>
  <actuator>
    <position name="left_act" joint="left_slide" kp="2000" forcerange="-20 20"/>
    <position name="right_act" joint="right_slide" kp="2000" forcerange="-20 20"/>
  </actuator>
</mujoco>
"""
ADAPTER = """\
tcp_site = "tcp"
fingers = ["left_finger", "right_finger"]
opening_joints = { left_slide = -1.0, right_slide = -1.0 }
opening_offset = 0.07

[preshapes.default]
open = { left_act = 0.0, right_act = 0.0 }
close = { left_act = 0.03, right_act = 0.03 }
"""
TCP_ADAPTER = ADAPTER.replace('tcp_site = "tcp"', "") + (
    '\n[tcp]\nbody = "palm"\npos = [0.0, 0.0, 0.06]\nquat = QUAT\n'
)
ACTUATOR_ADAPTER = ADAPTER + '\n[actuators.extra]\njoint = "left_slide"\nSETTING\n'


def sim(id: str, *args: str, names: tuple[str, ...] = (), files: dict | None = None) -> Case:
    """A ``simulate`` case on OUT = {tmp}/o, which must not be created."""
    given = {"--hypotheses", "--hypotheses-from"} & set(args)
    count = () if given else ("--hypotheses", "2")
    argv = ("simulate", *args, *count, "--no-progress", "--out", OUT)
    return Case(id, argv, names=names, untouched=(OUT,), files=files or {})


def option(flag: str, value: str, *names: str, obj: str = "box", shown: str = "") -> Case:
    """``simulate box FLAG VALUE``: the error names the value (as ``shown``, where Python
    spells the number another way) and ``names``."""
    return sim(f"{flag[2:]}={value}", obj, flag, value, names=(shown or value, *names))


def gripper(id: str, adapter: str, *names: str) -> Case:
    """``simulate box --gripper {tmp}/g/hand.xml`` with this adapter beside the model."""
    files = {"g/hand.xml": GRIPPER_XML, "g/hand.toml": adapter}
    return sim(id, "box", "--gripper", "{tmp}/g/hand.xml", names=("hand.toml", *names),
               files=files)  # fmt: skip


def context_file(id: str, text: str, *names: str) -> Case:
    """``simulate box --context {tmp}/c.toml`` with this file."""
    return sim(id, "box", "--context", "{tmp}/c.toml", names=("c.toml", *names),
               files={"c.toml": text})  # fmt: skip


def mesh(id: str, name: str, content: str | bytes, *names: str) -> Case:
    """``simulate {tmp}/NAME`` with this file."""
    return sim(id, "{tmp}/" + name, names=(name, *names), files={name: content})


def given(id: str, name: str, content: str | bytes, *names: str) -> Case:
    """``simulate box --hypotheses-from {tmp}/NAME`` with this file."""
    argv = ("simulate", "box", "--hypotheses-from", "{tmp}/" + name, "--no-progress",
            "--out", OUT)  # fmt: skip
    return Case(id, argv, names=names, untouched=(OUT,), files={name: content})


URDF = """<robot name="part">
  <link name="base_link">
    <inertial><mass value="0.2"/><origin xyz="0.02 0.02 0.02"/>
      <inertia ixx="1e-4" iyy="1e-4" izz="1e-4" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><geometry><mesh filename="cube.obj" scale="1 1 1"/></geometry></visual>
  </link>
</robot>
"""


def urdf(id: str, text: str, *names: str) -> Case:
    """``simulate {tmp}/part.urdf`` with this object file beside a valid cube.obj."""
    return sim(id, "{tmp}/part.urdf", "--decomposition", "hull", names=names,
               files={"part.urdf": text, "cube.obj": CUBE_OBJ})  # fmt: skip


def sweep(id: str, *args: str, names: tuple[str, ...] = ()) -> Case:
    count = () if "--samples" in args else ("--samples", "2")
    argv = ("sweep", *args, *count, "--no-progress", "--out", OUT)
    return Case(id, argv, names=names, untouched=(OUT,))


CASES = [
    # ------------------------------------------------------------------------ object specs
    sim("unknown-object", "nosuchthing", names=("nosuchthing",)),
    sim("box-zero-size", "box:0x0.1x0.1", names=("box:0x0.1x0.1",)),
    sim("box-negative-size", "box:-1x0.1x0.1", names=("box:-1x0.1x0.1",)),
    sim("box-nan-size", "box:nanx0.1x0.1", names=("box:nanx0.1x0.1",)),
    sim("box-huge-size", "box:1e300x0.1x0.1", names=("box:1e300x0.1x0.1",)),
    sim("box-tiny-size", "box:1e-9x0.1x0.1", names=("box:1e-9x0.1x0.1",)),
    sim("box-two-sizes", "box:0.1x0.1", names=("box:0.1x0.1",)),
    sim("sphere-huge", "sphere:50", names=("sphere:50",)),
    sim("mug-with-size", "mug:0.1", names=("mug:0.1",)),
    sim("object-twice", "box", "box", names=("box",)),
    sim("two-files-one-name", "{tmp}/a/cube.obj", "{tmp}/b/cube.obj", names=("cube",),
        files={"a/cube.obj": CUBE_OBJ, "b/cube.obj": CUBE_OBJ}),
    sim("hive-null-name", "{tmp}/__HIVE_DEFAULT_PARTITION__.obj",
        names=("__HIVE_DEFAULT_PARTITION__",),
        files={"__HIVE_DEFAULT_PARTITION__.obj": CUBE_OBJ}),
    sim("name-too-long", "{tmp}/" + "n" * 250 + ".obj", names=("n" * 250,),
        files={"n" * 250 + ".obj": CUBE_OBJ}),
    # --------------------------------------------------------------------------- mesh files
    sim("missing-mesh", "{tmp}/none.obj", names=("none.obj", "does not exist")),
    sim("directory-as-mesh", "{tmp}/meshes.obj", names=("meshes.obj", "directory"),
        files={"meshes.obj/readme.txt": "not a mesh"}),
    sim("directory-without-suffix", "{tmp}/meshes", names=("meshes", "directory"),
        files={"meshes/readme.txt": "not a mesh"}),
    mesh("empty-obj", "empty.obj", ""),
    mesh("empty-stl", "empty.stl", b""),
    mesh("empty-ply", "empty.ply", b""),
    mesh("garbage-obj", "garbage.obj", b"\x00\xff\x13 not an obj \x89PNG\r\n"),
    mesh("garbage-stl", "garbage.stl", b"solid x\nfacet normal nonsense\n"),
    mesh("garbage-ply", "garbage.ply", b"ply\nformat binary_little_endian 1.0\nelement v 9\n"),
    mesh("garbage-glb", "garbage.glb", b"glTF\x02\x00\x00\x00garbage"),
    mesh("vertices-only", "points.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n", "0 faces"),
    mesh("nan-vertex", "nan.obj", CUBE_OBJ.replace("v 0 0 0\n", "v nan 0 0\n", 1), "nan"),
    mesh("flat-mesh", "flat.obj", "v 0 0 0\nv 0.1 0 0\nv 0 0.1 0\nf 1 2 3\nf 1 3 2\n"),
    mesh("millimetre-mesh", "mm.obj", CUBE_OBJ.replace("0.04", "40"), "millimetres"),
    mesh("tiny-mesh", "tiny.obj", CUBE_OBJ.replace("0.04", "0.00001"), "1e-05"),
    mesh("bad-face-index", "index.obj", CUBE_OBJ + "f 1 2 99\n"),
    mesh("unsupported-extension", "cube.xyz", CUBE_OBJ, ".xyz"),
    sim("max-faces-exceeded", "{tmp}/cube.obj", "--max-faces", "3", names=("cube.obj", "12"),
        files={"cube.obj": CUBE_OBJ}),
    # ----------------------------------------------------------------------- object files
    urdf("urdf-garbage", "<robot name='x'><link", "part.urdf"),
    urdf("urdf-empty", "", "part.urdf"),
    urdf("urdf-mass-negative", URDF.replace('value="0.2"', 'value="-1"'), "part.urdf", "-1"),
    urdf("urdf-mass-tiny", URDF.replace('value="0.2"', 'value="1e-300"'), "1e-300"),
    urdf("urdf-mass-nan", URDF.replace('value="0.2"', 'value="nan"'), "part.urdf", "nan"),
    urdf("urdf-missing-mesh", URDF.replace("cube.obj", "gone.obj"), "gone.obj"),
    urdf("urdf-mesh-scale-zero", URDF.replace('scale="1 1 1"', 'scale="0 1 1"'), "part.urdf"),
    urdf("urdf-no-link", "<robot name='x'/>", "part.urdf"),
    # ------------------------------------------------------------------------ physical values
    option("--density", "1e-300", "kg/m^3"),
    option("--density", "1e300", "kg/m^3", shown="1e+300"),
    option("--density", "0"),
    option("--density", "-5"),
    option("--density", "nan"),
    option("--density", "inf"),
    option("--density", "heavy"),
    option("--density", "0.5", "kg/m^3"),
    option("--density", "50000", "kg/m^3"),
    option("--mass", "1e-300", "kg"),
    option("--mass", "1e300", "kg", shown="1e+300"),
    option("--mass", "0"),
    option("--mass", "-1"),
    option("--mass", "nan"),
    option("--mass", "inf"),
    option("--mass", "20000", "kg"),
    option("--friction", "-0.1"),
    option("--friction", "nan"),
    option("--friction", "inf"),
    option("--friction", "1e300", shown="1e+300"),
    option("--friction", "50"),
    option("--friction", "rough"),
    option("--table-friction", "-1"),
    option("--table-friction", "nan"),
    option("--table-friction", "1e300", shown="1e+300"),
    option("--grip-force", "0"),
    option("--grip-force", "-5"),
    option("--grip-force", "nan"),
    option("--grip-force", "inf"),
    option("--grip-force", "1e300", shown="1e+300"),
    sim("grip-force-on-user-gripper", "box", "--gripper", "{tmp}/g/hand.xml", "--grip-force",
        "10", names=("grip_force",), files={"g/hand.xml": GRIPPER_XML, "g/hand.toml": ADAPTER}),
    # ------------------------------------------------------------------------ counts and names
    option("--hypotheses", "0"),
    option("--hypotheses", "-1"),
    option("--hypotheses", "1000000001"),
    option("--hypotheses", "many"),
    option("--hypotheses", "1.5"),
    option("--seed", "-1"),
    option("--seed", "9223372036854775808"),
    option("--seed", "x"),
    option("--workers", "0"),
    option("--workers", "-2"),
    option("--max-faces", "0"),
    option("--decomposition", "nosuch"),
    option("--sampler", "nosuch"),
    option("--backend", "nosuch"),
    option("--preshape", "nosuch"),
    sim("preshape-of-another-gripper", "box", "--gripper", "sdh", "--preshape", "c0",
        names=("c0",)),
    option("--gripper", "nosuch"),
    sim("gripper-missing-model", "box", "--gripper", "{tmp}/none.xml", names=("none.xml",)),
    sim("gripper-model-is-directory", "box", "--gripper", "{tmp}/g.xml",
        names=("g.xml", "directory"),
        files={"g.xml/x": ""}),
    sim("gripper-without-adapter", "box", "--gripper", "{tmp}/g/hand.xml", names=("hand.toml",),
        files={"g/hand.xml": GRIPPER_XML}),
    sim("gripper-garbage-model", "box", "--gripper", "{tmp}/g/hand.xml", names=("hand.xml",),
        files={"g/hand.xml": "<mujoco><worldbody><body", "g/hand.toml": ADAPTER}),
    sim("nworld-without-warp", "box", "--nworld", "4", names=("--nworld",)),
    sim("device-without-warp", "box", "--device", "cuda:0", names=("--device",)),
    sim("address-with-warp", "box", "--backend", "warp", "--address", "auto",
        names=("--address",)),
    sim("address-with-local", "box", "--address", "auto", names=("--address",)),
    # ----------------------------------------------------------------------------- contexts
    option("--context", "table:999", "999", "stable poses"),
    sim("context=table:999-mesh", "{tmp}/cube.obj", "--context", "table:999",
        names=("table:999", "stable poses"), files={"cube.obj": CUBE_OBJ}),
    option("--context", "bin:50", "stable poses"),
    option("--context", "shelf:1000", "stable poses"),
    option("--context", "table:-1"),
    option("--context", "table:x"),
    option("--context", "table:1.5"),
    option("--context", "nosuch"),
    option("--context", "free_float:1"),
    sim("context-twice", "box", "--context", "table:0", "--context", "table:00",
        names=("table:0",)),
    sim("context-file-missing", "box", "--context", "{tmp}/none.toml", names=("none.toml",)),
    sim("context-file-directory", "box", "--context", "{tmp}/c.toml", names=("c.toml",),
        files={"c.toml/x": ""}),
    context_file("context-file-empty", "", "name"),
    context_file("context-file-garbage", "\x00\x01 = = [", "TOML"),
    context_file("context-file-stable-pose-999",
                 'name = "far"\nplacement = { stable_pose = 999 }\n', "stable_pose", "999"),
    context_file("context-file-stable-pose-negative",
                 'name = "far"\nplacement = { stable_pose = -1 }\n', "stable_pose", "-1"),
    context_file("context-file-gravity", 'name = "g"\ngravity = -9.81\n', "gravity", "-9.81"),
    context_file("context-file-gravity-nan", 'name = "g"\ngravity = nan\n', "gravity", "nan"),
    context_file("context-file-lift", 'name = "g"\nlift_height = 0\n', "lift_height"),
    context_file("context-file-unknown-key", 'name = "g"\ncolour = "red"\n', "colour"),
    context_file("context-file-bad-name", 'name = "a b"\n', "name", "a b"),
    context_file("context-file-builtin-name", 'name = "table"\n', "name", "table"),
    context_file("context-file-box-size",
                 'name = "g"\n[[elements]]\ntype = "box"\nsize = [0.1, -1, 0.1]\n',
                 "elements[0].size"),
    context_file("context-file-zero-quaternion",
                 'name = "g"\n[[elements]]\ntype = "plane"\n'
                 "pose = { quaternion = [0, 0, 0, 0] }\n", "quaternion"),
    context_file("context-file-friction",
                 'name = "g"\n[[elements]]\ntype = "plane"\nfriction = 1e300\n', "friction"),
    # ------------------------------------------------------------------------------ grippers
    gripper("tcp-quat-zero", TCP_ADAPTER.replace("QUAT", "[0.0, 0.0, 0.0, 0.0]"),
            "[tcp] quat", "[0.0, 0.0, 0.0, 0.0]"),
    gripper("tcp-quat-short", TCP_ADAPTER.replace("QUAT", "[1.0, 0.0]"), "[tcp] quat"),
    gripper("tcp-quat-nan", TCP_ADAPTER.replace("QUAT", "[nan, 0.0, 0.0, 0.0]"), "[tcp] quat"),
    gripper("tcp-pos-huge", TCP_ADAPTER.replace("[0.0, 0.0, 0.06]", "[1e300, 0.0, 0.0]")
            .replace("QUAT", "[1.0, 0.0, 0.0, 0.0]"), "[tcp] pos", "1e+300"),
    gripper("opening-offset-negative", ADAPTER.replace("= 0.07", "= -1"),
            "opening_offset", "-1"),
    gripper("opening-offset-huge", ADAPTER.replace("= 0.07", "= 1e300"),
            "opening_offset", "1e+300"),
    gripper("opening-offset-text", ADAPTER.replace("= 0.07", '= "wide"'),
            "opening_offset", "wide"),
    gripper("opening-weight-huge",
            ADAPTER.replace("left_slide = -1.0", "left_slide = 1e300"), "opening_joints"),
    gripper("kp-negative", ACTUATOR_ADAPTER.replace("SETTING", "kp = -5.0"), "kp", "-5"),
    gripper("kp-zero", ACTUATOR_ADAPTER.replace("SETTING", "kp = 0.0"), "kp", "0"),
    gripper("kv-negative", ACTUATOR_ADAPTER.replace("SETTING", "kp = 10.0\nkv = -1.0"), "kv"),
    gripper("forcerange-reversed",
            ACTUATOR_ADAPTER.replace("SETTING", "kp = 10.0\nforcerange = [20.0, -20.0]"),
            "forcerange"),
    gripper("ctrlrange-reversed",
            ACTUATOR_ADAPTER.replace("SETTING", "kp = 10.0\nctrlrange = [0.03, 0.0]"),
            "ctrlrange"),
    gripper("adapter-garbage", "\x00 = [[[", "TOML"),
    gripper("adapter-empty", "", "tcp_site"),
    gripper("adapter-unknown-key", ADAPTER + "colour = 1\n", "colour"),
    gripper("adapter-unknown-finger", ADAPTER.replace('"left_finger",', '"thumb",'), "thumb"),
    gripper("adapter-close-nan",
            ADAPTER.replace("close = { left_act = 0.03", "close = { left_act = nan"),
            "left_act"),
    # --------------------------------------------------------------------- given hypotheses
    sim("hypotheses-from-missing", "box", "--hypotheses-from", "{tmp}/none.csv",
        names=("none.csv",)),
    sim("hypotheses-from-directory", "box", "--hypotheses-from", "{tmp}/p.csv",
        names=("p.csv",), files={"p.csv/x": ""}),
    given("hypotheses-from-empty-csv", "p.csv", "", "p.csv"),
    given("hypotheses-from-header-only", "p.csv", "x,y,z,qw,qx,qy,qz\n", "p.csv"),
    given("hypotheses-from-garbage-csv", "p.csv", b"\x00\xff\xfe garbage\n\x01,\x02", "p.csv"),
    given("hypotheses-from-missing-column", "p.csv", "x,y,z,qw,qx,qy\n0,0,0,1,0,0\n", "qz"),
    given("hypotheses-from-nan", "p.csv", "x,y,z,qw,qx,qy,qz\nnan,0,0,1,0,0,0\n", "p.csv"),
    given("hypotheses-from-zero-quaternion", "p.csv", "x,y,z,qw,qx,qy,qz\n0,0,0,0,0,0,0\n",
          "p.csv"),
    given("hypotheses-from-text-number", "p.csv", "x,y,z,qw,qx,qy,qz\na,0,0,1,0,0,0\n", "p.csv"),
    given("hypotheses-from-repeated-id", "p.csv",
          "id,x,y,z,qw,qx,qy,qz\n1,0,0,0,1,0,0,0\n1,0,0,0,1,0,0,0\n", "id"),
    given("hypotheses-from-negative-id", "p.csv", "id,x,y,z,qw,qx,qy,qz\n-4,0,0,0,1,0,0,0\n",
          "-4"),
    given("hypotheses-from-far-pose", "p.csv", "x,y,z,qw,qx,qy,qz\n1e300,0,0,1,0,0,0\n",
          "p.csv", "1e+300"),
    given("hypotheses-from-millimetres", "p.csv", "x,y,z,qw,qx,qy,qz\n0,0,120,1,0,0,0\n",
          "p.csv", "120", "millimetres"),
    given("hypotheses-from-garbage-npy", "p.npy", b"\x93NUMPY garbage", "p.npy"),
    given("hypotheses-from-empty-npy", "p.npy", b"", "p.npy"),
    given("hypotheses-from-garbage-h5", "p.h5", b"not hdf5 at all", "p.h5"),
    given("hypotheses-from-garbage-parquet", "p.parquet", b"PAR1 not parquet", "p.parquet"),
    given("hypotheses-from-unknown-suffix", "p.txt", "0 0 0 1 0 0 0\n", "p.txt"),
    sim("hypotheses-from-with-hypotheses", "box", "--hypotheses-from", "{tmp}/p.csv",
        "--hypotheses", "5", names=("--hypotheses",),
        files={"p.csv": "x,y,z,qw,qx,qy,qz\n0,0,0,1,0,0,0\n"}),
    sim("hypotheses-from-with-sampler", "box", "--hypotheses-from", "{tmp}/p.csv",
        "--sampler", "top_down", names=("--sampler",),
        files={"p.csv": "x,y,z,qw,qx,qy,qz\n0,0,0,1,0,0,0\n"}),
    sim("tcp-offset-zero-quaternion", "box", "--hypotheses-from", "{tmp}/p.csv",
        "--tcp-offset", "0,0,0.1,0,0,0,0", names=("[0.0, 0.0, 0.0, 0.0]",),
        files={"p.csv": "x,y,z,qw,qx,qy,qz\n0,0,0,1,0,0,0\n"}),
    sim("tcp-offset-nan", "box", "--hypotheses-from", "{tmp}/p.csv", "--tcp-offset",
        "nan,0,0.1", names=("nan",), files={"p.csv": "x,y,z,qw,qx,qy,qz\n0,0,0,1,0,0,0\n"}),
    sim("tcp-offset-far", "box", "--hypotheses-from", "{tmp}/p.csv", "--tcp-offset",
        "0,0,1e6", names=("1000000.0",), files={"p.csv": "x,y,z,qw,qx,qy,qz\n0,0,0,1,0,0,0\n"}),
    sim("tcp-offset-text", "box", "--tcp-offset", "a,b,c", names=("a,b,c",)),
    sim("tcp-offset-two-numbers", "box", "--tcp-offset", "1,2", names=("1,2",)),
    sim("tcp-offset-without-file", "box", "--tcp-offset", "0,0,0.1", names=("--tcp-offset",)),
    Case("out-is-a-file", ("simulate", "box", "--hypotheses", "2", "--out", "{tmp}/file"),
         names=("file",), files={"file": "x"}),
    # --------------------------------------------------- the shared YCB meshes (skipped if absent)
    sim("ycb-folder", YCB + "/YcbCrackerBox",
        names=("YcbCrackerBox", "is a directory", "model.urdf, textured_simple_reoriented.obj")),
    sim("ycb-table-999", YCB + "/YcbTomatoSoupCan/model.urdf", "--context", "table:999",
        "--decomposition", "hull", names=("table:999", "YcbTomatoSoupCan", "stable poses")),
    sim("ycb-density", YCB + "/YcbTomatoSoupCan/textured_simple_reoriented.obj", "--density",
        "1e-300", names=("1e-300", "kg/m^3")),
    sim("ycb-mass", YCB + "/YcbCrackerBox/model.urdf", "--mass", "1e300", names=("1e+300",)),
    # ----------------------------------------------------------------------------- sweep
    sweep("sweep-samples-zero", "--samples", "0", names=("0",)),
    sweep("sweep-samples-text", "--samples", "lots", names=("lots",)),
    sweep("sweep-seed-negative", "--seed", "-1", names=("-1",)),
    sweep("sweep-workers-zero", "--workers", "0", names=("0",)),
    sweep("sweep-unknown-gripper", "--gripper", "nosuch", "--force-range", "1", "2",
          names=("nosuch",)),
    sweep("sweep-unknown-force-param", "--force-param", "squeeze", "--force-range", "1", "2",
          names=("squeeze",)),
    sweep("sweep-force-range-reversed", "--force-range", "15", "1", names=("15",)),
    sweep("sweep-force-range-negative", "--force-range", "-1", "5", names=("-1",)),
    sweep("sweep-force-range-nan", "--force-range", "nan", "5", names=("nan",)),
    sweep("sweep-force-range-huge", "--force-range", "1", "1e300", names=("1e+300",)),
    sweep("sweep-force-range-text", "--force-range", "1", "strong", names=("strong",)),
    sweep("sweep-sdh-without-range", "--gripper", "sdh", "--force-param", "proximal_torque",
          names=("--force-range",)),
    sweep("sweep-friction-smooth-negative", "--friction-smooth", "-1", names=("-1",)),
    sweep("sweep-friction-smooth-nan", "--friction-smooth", "nan", names=("nan",)),
    sweep("sweep-friction-rough-huge", "--friction-rough", "1e300", names=("1e+300",)),
    sweep("sweep-friction-rough-inf", "--friction-rough", "inf", names=("inf",)),
    Case("sweep-out-is-a-file", ("sweep", "--samples", "2", "--out", "{tmp}/file"),
         names=("file",), files={"file": "x"}),
]  # fmt: skip


@pytest.mark.parametrize("case", CASES, ids=[c.id for c in CASES])
def test_refused(case, tmp_path):
    if any(YCB in a for a in case.argv) and not (SHARED / "data" / "ycb").is_dir():
        pytest.skip(f"the YCB test meshes are not at {SHARED / 'data' / 'ycb'} (outside the repo)")
    assert_refused(case, tmp_path)

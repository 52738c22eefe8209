"""Object files (URDF, MJCF): geometry, mass, centre of mass and inertia read from the file,
checked against MuJoCo's own reading of the same file; every refusal; the density guess."""

from __future__ import annotations

import json
import re
import subprocess
import sys
import warnings
import xml.etree.ElementTree as ET
from pathlib import Path

import mujoco
import numpy as np
import pytest
import trimesh
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose

from grasplens.cli import main
from grasplens.errors import ConfigError, MassGuessWarning, MeshError
from grasplens.geometry.se3 import quat_to_matrix
from grasplens.objects import (
    MASS_SOURCES,
    ObjectModel,
    describe,
    load_mesh,
    load_object,
    read_description,
)

BOX = (0.1, 0.06, 0.04)  # extents of the test mesh, metres
INERTIA = "3e-4 2e-4 1.5e-4"

URDF = """<robot name="part">
  <mujoco><compiler fusestatic="false" discardvisual="false" strippath="false"/></mujoco>
  <link name="base_link">
    <inertial>
      <origin xyz="0.012 0.03 0.025" rpy="0.3 -0.2 0.5"/>
      <mass value="0.25"/>
      <inertia ixx="3e-4" ixy="1e-5" ixz="-2e-5" iyy="2e-4" iyz="3e-5" izz="1.5e-4"/>
    </inertial>
    <visual>
      <origin xyz="0.01 0.02 0.03" rpy="0 0 1.5707963267948966"/>
      <geometry><mesh filename="meshes/box.obj" scale="2 1 1"/></geometry>
    </visual>
    <collision>
      <geometry><mesh filename="meshes/box.obj"/></geometry>
    </collision>
  </link>
</robot>
"""

MJCF = """<mujoco model="part">
  <compiler angle="radian" meshdir="assets"/>
  <default>
    <default class="visual"><geom type="mesh" contype="0" conaffinity="0" group="2"/></default>
  </default>
  <asset><mesh name="shell" file="box.obj" scale="2 1 1"/></asset>
  <worldbody>
    <body name="part" pos="0 0 0.1">
      <freejoint/>
      <inertial pos="0.012 0.03 0.025" mass="0.25" euler="0.3 -0.2 0.5"
                diaginertia="3e-4 2e-4 1.5e-4"/>
      <geom class="visual" mesh="shell" pos="0.01 0.02 0.03" euler="0 0 1.5707963267948966"/>
    </body>
  </worldbody>
</mujoco>
"""

#: Bounds of the test box scaled by (2, 1, 1), turned a quarter about z and moved to
#: (0.01, 0.02, 0.03): what both files above place in the object frame.
PLACED_BOUNDS = [[-0.02, -0.08, 0.01], [0.04, 0.12, 0.05]]


def _box(path: Path, extents=BOX) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    trimesh.creation.box(extents=extents).export(path)
    return path


def _write(path: Path, text: str) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
    return path


@pytest.fixture
def urdf(tmp_path) -> Path:
    _box(tmp_path / "meshes" / "box.obj")
    return _write(tmp_path / "part.urdf", URDF)


@pytest.fixture
def mjcf(tmp_path) -> Path:
    _box(tmp_path / "assets" / "box.obj")
    return _write(tmp_path / "part.xml", MJCF)


def _rpy_matrix(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """URDF's rpy written out: fixed axes x, then y, then z (R = Rz Ry Rx)."""
    cr, sr, cp, sp, cy, sy = (f(a) for a in (roll, pitch, yaw) for f in (np.cos, np.sin))
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return rz @ ry @ rx


def _mujoco_body(path: Path) -> tuple[float, np.ndarray, np.ndarray]:
    """(mass, centre of mass, full inertia about it) of body 1 as MuJoCo compiles ``path``."""
    model = mujoco.MjModel.from_xml_path(str(path))
    rot = quat_to_matrix(model.body_iquat[1])
    return (
        float(model.body_mass[1]),
        model.body_ipos[1].copy(),
        rot @ np.diag(model.body_inertia[1]) @ rot.T,
    )


# ------------------------------------------------------------------------------------------ YCB
def test_the_ycb_cracker_box_urdf_gives_its_file_mass_and_the_mesh_it_names(ycb_urdf):
    path = ycb_urdf("YcbCrackerBox")
    inertial = ET.parse(path).getroot().find("link/inertial")
    file_mass = float(inertial.find("mass").get("value"))
    file_com = [float(v) for v in inertial.find("origin").get("xyz").split()]
    obj = load_object(path, decomposition="hull")
    assert obj.name == "YcbCrackerBox"  # the robot name "model.urdf" says nothing
    assert obj.mass == pytest.approx(file_mass) and obj.mass == pytest.approx(0.411)
    assert obj.mass_source == "file"
    assert_allclose(obj.com, file_com, atol=1e-12)
    assert_allclose(obj.inertia, np.eye(3) * 1e-3, atol=1e-15)
    visual = path.parent / "textured_simple_reoriented.obj"
    assert obj.source == str(path) and obj.mesh_file == str(visual)
    assert obj.mesh_hash == load_object(visual, decomposition="hull", mass=1.0).mesh_hash


def test_a_ycb_visual_origin_turns_the_mesh_into_the_link_frame(ycb_urdf):
    path = ycb_urdf("YcbMustardBottle")  # <visual><origin rpy="0 0 1.57"/>
    obj = load_object(path, decomposition="hull")
    plain = load_mesh(path.parent / "textured_simple_reoriented.obj")
    turned = plain.vertices @ _rpy_matrix(0.0, 0.0, 1.57).T
    assert_allclose(obj.mesh.bounds, [turned.min(axis=0), turned.max(axis=0)], atol=1e-9)
    assert obj.mass == pytest.approx(0.603) and obj.mass_source == "file"


# ----------------------------------------------------------------------------------------- URDF
def test_a_urdf_inertial_is_read_exactly_as_mujoco_reads_it(urdf):
    obj = load_object(urdf, decomposition="hull")
    assert (obj.name, obj.mass, obj.mass_source) == ("part", 0.25, "file")
    assert_allclose(obj.com, [0.012, 0.03, 0.025], atol=1e-15)
    local = np.array([[3e-4, 1e-5, -2e-5], [1e-5, 2e-4, 3e-5], [-2e-5, 3e-5, 1.5e-4]])
    rot = _rpy_matrix(0.3, -0.2, 0.5)
    assert_allclose(obj.inertia, rot @ local @ rot.T, rtol=0, atol=1e-16)
    mass, com, inertia = _mujoco_body(urdf)
    assert mass == pytest.approx(obj.mass)
    assert_allclose(obj.com, com, atol=1e-12)
    assert_allclose(obj.inertia, inertia, atol=1e-12)


def test_a_urdf_mesh_is_resolved_from_the_file_scaled_and_placed_by_its_origin(urdf):
    obj = load_object(urdf, decomposition="hull")
    assert obj.mesh_file == str(urdf.parent / "meshes" / "box.obj")
    assert_allclose(obj.mesh.bounds, PLACED_BOUNDS, atol=1e-12)
    assert obj.volume == pytest.approx(2 * np.prod(BOX), rel=1e-9)


def test_a_millimetre_mesh_with_scale_0_001_is_scaled_before_the_size_check(tmp_path, urdf):
    _box(tmp_path / "meshes" / "box_mm.obj", extents=(100.0, 60.0, 40.0))
    text = URDF.replace('meshes/box.obj" scale="2 1 1"', 'meshes/box_mm.obj" scale="0.001"')
    with pytest.raises(MeshError, match="looks like millimetres"):
        load_object(tmp_path / "meshes" / "box_mm.obj", mass=1.0)  # alone it is refused
    obj = load_object(_write(tmp_path / "mm.urdf", text), decomposition="hull")
    assert_allclose(np.sort(obj.extents), np.sort(BOX), rtol=1e-9)


def test_without_a_visual_mesh_the_collision_mesh_is_the_geometry(tmp_path, urdf):
    _box(tmp_path / "meshes" / "hull.stl", extents=(0.1, 0.1, 0.1))
    text = re.sub(r"<visual>.*</visual>", "", URDF, flags=re.DOTALL)
    text = text.replace('<mesh filename="meshes/box.obj"/>', '<mesh filename="meshes/hull.stl"/>')
    obj = load_object(_write(tmp_path / "c.urdf", text), decomposition="hull")
    assert obj.mesh_file == str(tmp_path / "meshes" / "hull.stl")
    assert_allclose(obj.extents, [0.1] * 3, rtol=1e-6)  # STL stores float32


@settings(max_examples=20, deadline=None)
@given(
    rpy=st.lists(st.floats(-np.pi, np.pi), min_size=3, max_size=3),
    ab=st.lists(st.floats(1e-5, 1e-3), min_size=2, max_size=2),
    t=st.floats(0.0, 1.0),
)
def test_any_urdf_inertial_origin_rotates_the_inertia_as_mujoco_does(tmp_path_factory, rpy, ab, t):
    a, b = ab  # the third moment keeps a rigid body's triangle inequality, with a margin
    moments = [a, b, abs(a - b) + (0.05 + 0.9 * t) * (a + b - abs(a - b))]
    folder = tmp_path_factory.mktemp("rpy")
    _box(folder / "meshes" / "box.obj")
    text = URDF.replace('rpy="0.3 -0.2 0.5"', f'rpy="{rpy[0]!r} {rpy[1]!r} {rpy[2]!r}"')
    text = re.sub(r"<inertia [^>]*>", '<inertia ixx="{}" ixy="0" ixz="0" iyy="{}" iyz="0" '
                  'izz="{}"/>'.format(*(repr(m) for m in moments)), text)  # fmt: skip
    path = _write(folder / "part.urdf", text)
    inertial = read_description(path).inertial
    assert inertial is not None
    _, com, inertia = _mujoco_body(path)
    assert_allclose(inertial.com, com, atol=1e-12)
    assert_allclose(inertial.inertia, inertia, rtol=0, atol=1e-9 * max(moments))


# ----------------------------------------------------------------------------------------- MJCF
def test_an_mjcf_inertial_is_read_exactly_as_mujoco_reads_it(mjcf):
    obj = load_object(mjcf, decomposition="hull")
    assert (obj.name, obj.mass, obj.mass_source) == ("part", 0.25, "file")
    assert obj.mesh_file == str(mjcf.parent / "assets" / "box.obj")  # compiler meshdir
    assert_allclose(obj.mesh.bounds, PLACED_BOUNDS, atol=1e-12)
    mass, com, inertia = _mujoco_body(mjcf)
    assert mass == pytest.approx(obj.mass)
    assert_allclose(obj.com, com, atol=1e-12)
    assert_allclose(obj.inertia, inertia, rtol=0, atol=1e-12)


@pytest.mark.parametrize(
    ("compilers", "folder"),
    [
        ('<compiler meshdir="m"/>', "m"),
        ('<compiler assetdir="a"/>', "a"),
        ('<compiler assetdir="a" meshdir="m"/>', "m"),  # meshdir wins in one element
        ('<compiler meshdir="m"/><compiler assetdir="a"/>', "a"),  # a later assetdir overrides
        ('<compiler assetdir="a"/><compiler meshdir="m"/>', "m"),
    ],
)
def test_the_mjcf_mesh_folder_is_the_one_mujoco_reads_from(tmp_path, compilers, folder):
    # Each folder holds a mesh of its own size: the one read is the one MuJoCo compiles.
    sizes = {"m": 0.01, "a": 0.03}
    for name, size in sizes.items():
        _box(tmp_path / name / "f.obj", (size,) * 3)
    path = _write(
        tmp_path / "o.xml",
        f'<mujoco>{compilers}<asset><mesh name="f" file="f.obj"/></asset><worldbody>'
        '<body name="b"><freejoint/><geom type="mesh" mesh="f"/></body></worldbody></mujoco>',
    )
    model = mujoco.MjModel.from_xml_path(str(path))
    assert np.ptp(model.mesh_vert[:, 0]) == pytest.approx(sizes[folder])
    assert read_description(path).mesh_path == tmp_path.resolve() / folder / "f.obj"


@pytest.mark.parametrize(
    "orientation",
    ['euler="17 -11 29"', 'axisangle="1 2 -1 40"', 'quat="0.9 0.1 -0.3 0.2"',
     'xyaxes="1 0.2 0 -0.1 1 0.3"', 'zaxis="0.2 -0.5 1"'],
)  # fmt: skip
def test_every_mjcf_orientation_and_the_degree_default_match_mujoco(tmp_path, mjcf, orientation):
    text = MJCF.replace('angle="radian" ', "").replace('euler="0.3 -0.2 0.5"', orientation)
    path = _write(
        tmp_path / "o.xml", text.replace('euler="0 0 1.5707963267948966"', 'euler="0 0 90"')
    )
    obj = load_object(path, decomposition="hull")
    _, com, inertia = _mujoco_body(path)
    assert_allclose(obj.inertia, inertia, rtol=0, atol=1e-12)
    assert_allclose(obj.mesh.bounds, PLACED_BOUNDS, atol=1e-12)


@pytest.mark.parametrize("seq", ["xyz", "XYZ", "zyx", "ZXY", "xzy"])
def test_mjcf_eulerseq_intrinsic_and_extrinsic_match_mujoco(tmp_path, mjcf, seq):
    text = MJCF.replace('angle="radian"', f'angle="radian" eulerseq="{seq}"')
    path = _write(tmp_path / f"{seq}.xml", text)
    _, _, inertia = _mujoco_body(path)
    assert_allclose(read_description(path).inertial.inertia, inertia, rtol=0, atol=1e-12)


@pytest.mark.parametrize(
    ("geom_attribute", "expected_mass"),
    [('density="300"', 300 * 2 * np.prod(BOX)), ('mass="0.07"', 0.07)],
)
def test_an_mjcf_geom_mass_or_density_gives_mass_and_the_mesh_inertia_as_mujoco(
    tmp_path, mjcf, geom_attribute, expected_mass
):
    text = re.sub(r"<inertial [^>]*/>", "", MJCF, flags=re.DOTALL)
    text = text.replace('<geom class="visual"', f'<geom type="mesh" {geom_attribute}')
    path = _write(tmp_path / "g.xml", text)
    obj = load_object(path, decomposition="hull")
    assert obj.mass == pytest.approx(expected_mass, rel=1e-9) and obj.mass_source == "file"
    mass, com, inertia = _mujoco_body(path)
    assert mass == pytest.approx(obj.mass, rel=1e-6)  # MuJoCo keeps mesh vertices as float32
    assert_allclose(obj.com, com, atol=1e-9)
    assert_allclose(obj.inertia, inertia, rtol=1e-5, atol=1e-12)


def test_the_visual_mesh_geom_is_the_geometry_beside_colliding_pieces(tmp_path, mjcf):
    _box(tmp_path / "assets" / "piece.obj", extents=(0.01, 0.01, 0.01))
    text = MJCF.replace(
        '<mesh name="shell" file="box.obj" scale="2 1 1"/>',
        '<mesh name="shell" file="box.obj" scale="2 1 1"/><mesh file="piece.obj"/>',
    ).replace("</body>", '<geom type="mesh" mesh="piece" mass="0"/></body>')
    obj = load_object(_write(tmp_path / "v.xml", text), decomposition="hull")
    assert obj.mesh_file == str(tmp_path / "assets" / "box.obj")
    assert obj.mass == 0.25


def test_a_file_without_a_mass_falls_back_to_density_times_volume_with_one_warning(tmp_path, urdf):
    text = re.sub(r"<inertial>.*</inertial>", "", URDF, flags=re.DOTALL)
    path = _write(tmp_path / "nomass.urdf", text)
    volume = 2 * np.prod(BOX)
    expected = (
        f"object 'part' has no mass in its file; using density 700 kg/m^3 x volume = "
        f"{700 * volume:.4g} kg; pass --mass KG"
    )
    with pytest.warns(MassGuessWarning) as record:
        obj = load_object(path, density=700.0, decomposition="hull")
    assert [str(w.message) for w in record] == [expected]
    assert obj.mass == pytest.approx(700 * volume) and obj.mass_source == "density"
    assert_allclose(obj.com, [0.01, 0.02, 0.03], atol=1e-12)  # the mesh's centroid
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        user = load_object(path, mass=0.3, decomposition="hull")
        builtin = load_object("box")  # a built-in is defined by its density: no warning
    assert (user.mass, user.mass_source) == (0.3, "user")
    assert builtin.mass_source == "density"


def test_mjcf_without_inertial_mass_or_density_is_a_density_guess(tmp_path, mjcf):
    text = re.sub(r"<inertial [^>]*/>", "", MJCF, flags=re.DOTALL)
    with pytest.warns(MassGuessWarning, match="object 'part' has no mass in its file"):
        obj = load_object(_write(tmp_path / "n.xml", text), decomposition="hull")
    assert obj.mass_source == "density"


def test_a_given_mass_wins_and_keeps_the_file_centre_of_mass(urdf):
    file = load_object(urdf, decomposition="hull")
    user = load_object(urdf, mass=0.5, decomposition="hull")
    assert (user.mass, user.mass_source) == (0.5, "user")
    assert_allclose(user.com, file.com, atol=0)
    assert_allclose(user.inertia, file.inertia * 2.0, rtol=1e-12)


def test_a_plain_mesh_file_is_a_density_guess_and_says_so(tmp_path):
    path = _box(tmp_path / "plain.stl")
    with pytest.warns(MassGuessWarning, match="object 'plain' has no mass in its file"):
        obj = load_object(path, decomposition="hull")
    assert obj.mass_source == "density" and obj.mesh_file == str(path)


@pytest.mark.parametrize(
    ("declared", "stem", "expected"),
    [("cracker", "model", "cracker"), ("model.urdf", "model", "folder"),
     ("robot", "thing", "thing"), ("", "thing", "thing")],
)  # fmt: skip
def test_the_declared_name_unless_generic_else_the_file_or_folder_name(
    tmp_path, declared, stem, expected
):
    _box(tmp_path / "folder" / "meshes" / "box.obj")
    path = _write(tmp_path / "folder" / f"{stem}.urdf", URDF.replace('"part"', f'"{declared}"'))
    assert load_object(path, decomposition="hull").name == expected


def test_an_unknown_mass_source_is_refused():
    box = load_object("box")
    with pytest.raises(ConfigError, match="mass_source 'guess' is unknown; expected one of file"):
        ObjectModel(box.name, box.mesh, 1.0, box.com, box.inertia, box.parts, "box",
                    box.mesh_hash, mass_source="guess")  # fmt: skip
    assert set(MASS_SOURCES) == {"file", "user", "density"}


# -------------------------------------------------------------------------------------- refusals
_NO_INERTIAL = (r"<inertial>.*</inertial>", "")
URDF_ERRORS = [
    # (pattern, replacement, expected part of the message)
    (
        "</link>",
        '</link><link name="lid"/>',
        "<robot> has 2 <link> elements ('base_link', 'lid'); expected one link",
    ),
    (
        r"<geometry><mesh filename=\"meshes/box.obj\" scale=\"2 1 1\"/></geometry>",
        "<geometry/>",
        "link 'base_link' <visual> has 0 shapes in <geometry>; expected one",
    ),
    (
        "</visual>",
        '</visual><visual><geometry><mesh filename="meshes/box.obj"/></geometry></visual>',
        "link 'base_link' has 2 <visual> meshes ('meshes/box.obj', 'meshes/box.obj'); expected one",
    ),
    (
        r"<visual>.*</collision>",
        '<visual><geometry><box size="1 1 1"/></geometry></visual>',
        "link 'base_link' has only primitive geometry (<box>); expected a <mesh filename=...>",
    ),
    (r"<visual>.*</collision>", "", "link 'base_link' has no <visual> or <collision> mesh"),
    (
        'filename="meshes/box.obj" scale',
        'filename=" " scale',
        "link 'base_link' <visual> <mesh> names no mesh file",
    ),
    (
        'filename="meshes/box.obj" scale',
        'filename="package://parts/meshes/box.obj" scale',
        "a package:// URI; expected a path relative to the file",
    ),
    (
        'filename="meshes/box.obj" scale',
        'filename="meshes/lid.obj" scale',
        "link 'base_link' <visual> <mesh> names mesh 'meshes/lid.obj', which does not exist at",
    ),
    (
        'scale="2 1 1"',
        'scale="2 0 1"',
        "<visual> <mesh scale> is '2 0 1'; expected positive factors",
    ),
    ('scale="2 1 1"', 'scale="2 1"', "<visual> <mesh scale> is '2 1'; expected 1 or 3 numbers"),
    (
        'xyz="0.01 0.02 0.03"',
        'xyz="0.01 nan 0.03"',
        "<visual> <origin xyz> is '0.01 nan 0.03'; expected 3 numbers (metres)",
    ),
    (
        "</inertial>",
        "</inertial><inertial/>",
        "link 'base_link' has 2 <inertial> elements; expected one",
    ),
    (
        '<mass value="0.25"/>',
        "",
        "link 'base_link' <inertial> has no <mass value=...>; expected the mass in kg",
    ),
    (
        '<mass value="0.25"/>',
        '<mass value="-1"/>',
        "<inertial> <mass value> is '-1'; expected a value > 0 (kg)",
    ),
    (
        '<mass value="0.25"/>',
        "<mass/>",
        "<inertial> <mass value> is missing; expected 1 number (kg)",
    ),
    (
        r"<inertia [^>]*/>",
        "",
        "link 'base_link' <inertial> has no <inertia>; expected <inertia ixx",
    ),
    ('izz="1.5e-4"', "", "<inertial> <inertia izz> is missing; expected 1 number (kg m^2)"),
    ('izz="1.5e-4"', 'izz="-1.5e-4"', "<inertial> <inertia> has principal moments"),
    ('izz="1.5e-4"', 'izz="1"', "which break the triangle inequality"),
]


@pytest.mark.parametrize(("pattern", "replacement", "expected"), URDF_ERRORS)
def test_every_invalid_urdf_is_one_line_naming_the_file_and_element(
    tmp_path, urdf, pattern, expected, replacement
):
    text = re.sub(pattern, replacement, URDF, count=1, flags=re.DOTALL)
    assert text != URDF
    path = _write(tmp_path / "bad.urdf", text)
    with pytest.raises(MeshError) as info:
        read_description(path)
    message = str(info.value)
    assert message.startswith(f"{str(path)!r}: ") and "\n" not in message
    assert expected in message, message


MJCF_ERRORS = [
    (
        "<worldbody>",
        '<include file="other.xml"/><worldbody>',
        "has <include>, which an object file cannot use",
    ),
    ('angle="radian"', 'angle="grad"', "<compiler angle> is 'grad'; expected 'degree' or 'radian'"),
    (
        'angle="radian"',
        'angle="radian" eulerseq="xyw"',
        "<compiler eulerseq> is 'xyw'; expected 3 of x, y, z",
    ),
    (
        'angle="radian"',
        'angle="radian" strippath="yes"',
        "<compiler strippath> is 'yes'; expected one of",
    ),
    (
        'angle="radian"',
        'angle="radian" inertiafromgeom="maybe"',
        "<compiler inertiafromgeom> is 'maybe'",
    ),
    (
        '<default class="visual">',
        "<default>",
        'a nested <default> has no class; expected class="name"',
    ),
    (
        'class="visual" mesh',
        'class="shiny" mesh',
        "body 'part' geom '(unnamed)' uses default class 'shiny', which no <default> defines",
    ),
    (
        'euler="0.3 -0.2 0.5"',
        'euler="0.3 -0.2 0.5" quat="1 0 0 0"',
        "body 'part' <inertial> has orientations quat, euler; expected at most one",
    ),
    (
        'euler="0.3 -0.2 0.5"',
        'quat="0 0 0 0"',
        "body 'part' <inertial> quat is '0 0 0 0'; expected a non-zero quaternion",
    ),
    (
        'euler="0.3 -0.2 0.5"',
        'axisangle="0 0 0 1"',
        "<inertial> axisangle is '0 0 0 1'; expected a non-zero axis",
    ),
    (
        'euler="0.3 -0.2 0.5"',
        'xyaxes="1 0 0 2 0 0"',
        "<inertial> xyaxes is '1 0 0 2 0 0'; expected two non-parallel axes",
    ),
    (
        'euler="0.3 -0.2 0.5"',
        'zaxis="0 0 0"',
        "<inertial> zaxis is '0 0 0'; expected a non-zero axis",
    ),
    (
        "<worldbody>",
        '<worldbody><geom name="floor" type="plane" size="1 1 1"/>',
        "<worldbody> has geom 'floor' outside the object's body",
    ),
    (
        "</worldbody>",
        '<body name="lid"/></worldbody>',
        "<worldbody> has 2 bodies ('part', 'lid'); expected one <body>",
    ),
    (
        "<freejoint/>",
        '<freejoint/><body name="handle"/>',
        "body 'part' has child body 'handle'; expected a single rigid body",
    ),
    (
        "<freejoint/>",
        '<joint name="hinge1"/>',
        "body 'part' has a hinge joint 'hinge1'; expected a free object",
    ),
    (
        "<freejoint/>",
        '<inertial pos="0 0 0" mass="1" diaginertia="1 1 1"/>',
        "body 'part' has 2 <inertial> elements; expected one",
    ),
    (
        'class="visual" mesh="shell"',
        'mesh="shell"',
        "body 'part' geom '(unnamed)' names mesh 'shell' but has type 'sphere'",
    ),
    (
        '<geom class="visual" mesh="shell"',
        '<geom type="box" size="1 1 1"',
        "body 'part' has no mesh geom (only box); expected <geom type=\"mesh\"",
    ),
    (
        "</body>",
        '<geom class="visual" mesh="shell"/></body>',
        "body 'part' has 2 mesh geoms ('(unnamed)', '(unnamed)'); expected one",
    ),
    (
        'class="visual" mesh="shell"',
        'class="visual"',
        "body 'part' geom '(unnamed)' has type 'mesh' but no mesh attribute",
    ),
    (
        'mesh="shell"',
        'mesh="lid"',
        "body 'part' geom '(unnamed)' names mesh 'lid', which no <asset><mesh> defines",
    ),
    (
        'file="box.obj" ',
        'vertex="0 0 0 1 0 0 0 1 0 0 0 1" ',
        "mesh 'shell' has no file attribute; expected file=",
    ),
    (
        'file="box.obj"',
        'file="lid.obj"',
        "mesh 'shell' file names mesh 'lid.obj', which does not exist at",
    ),
    (
        'scale="2 1 1"',
        'scale="-2 1 1"',
        "mesh 'shell' scale is '-2 1 1'; expected positive factors",
    ),
    ('pos="0.01 0.02 0.03"', 'fromto="0 0 0 0 0 1"', "body 'part' geom '(unnamed)' has fromto"),
    (
        'pos="0.012 0.03 0.025" mass="0.25"',
        'pos="0.012 0.03 0.025"',
        "body 'part' <inertial> mass is missing; expected 1 number (kg)",
    ),
    (
        'pos="0.012 0.03 0.025" mass',
        "mass",
        "body 'part' <inertial> pos is missing; expected 3 numbers",
    ),
    (
        'diaginertia="3e-4 2e-4 1.5e-4"',
        'diaginertia="3e-4 2e-4 1.5e-4" fullinertia="1 1 1 0 0 0"',
        "body 'part' <inertial> has both diaginertia and fullinertia; expected one of them",
    ),
    (
        'diaginertia="3e-4 2e-4 1.5e-4"',
        "",
        "has neither diaginertia nor fullinertia; expected one of them",
    ),
    (
        'diaginertia="3e-4 2e-4 1.5e-4"',
        'diaginertia="3e-4 2e-4 1"',
        "body 'part' <inertial> has principal moments",
    ),
]
_NO_MJCF_INERTIAL = (r"<inertial [^>]*/>", "")
MJCF_MASS_ERRORS = [
    (
        'class="visual" mesh',
        'class="visual" density="-3" mesh',
        "body 'part' geom '(unnamed)' density is '-3'; expected a value >= 0",
    ),
    (
        "</body>",
        '<geom name="weight" type="sphere" size="0.01" mass="0.2"/></body>',
        "body 'part' has no <inertial>, and geoms besides the mesh geom '(unnamed)' add mass "
        "('weight')",
    ),
]


@pytest.mark.parametrize(
    ("pattern", "replacement", "expected", "without_inertial"),
    [(*case, False) for case in MJCF_ERRORS] + [(*case, True) for case in MJCF_MASS_ERRORS],
)
def test_every_invalid_mjcf_is_one_line_naming_the_file_and_element(
    tmp_path, mjcf, pattern, replacement, expected, without_inertial
):
    text = re.sub(*_NO_MJCF_INERTIAL, MJCF, flags=re.DOTALL) if without_inertial else MJCF
    changed = re.sub(pattern, replacement, text, count=1, flags=re.DOTALL)
    assert changed != text
    path = _write(tmp_path / "bad.xml", changed)
    with pytest.raises(MeshError) as info:
        read_description(path)
    message = str(info.value)
    assert message.startswith(f"{str(path)!r}: ") and "\n" not in message
    assert expected in message, message


@pytest.mark.parametrize(
    ("content", "expected"),
    [
        ('<?xml version="1.0"?><!DOCTYPE r [<!ENTITY a "x">]><robot name="&a;"/>',
         "declares a DTD or entities (<!DOCTYPE>/<!ENTITY>); expected plain XML"),
        ("<robot><link></robot>", "is not well-formed XML"),
        ('<robot xmlns:xacro="http://www.ros.org/wiki/xacro"><xacro:macro name="m"/></robot>',
         "has a namespaced element"),
        ("<sdf/>", "root element is <sdf>; expected <robot> (URDF) or <mujoco> (MJCF)"),
    ],
)  # fmt: skip
def test_files_that_are_not_plain_urdf_or_mjcf_are_refused(tmp_path, content, expected):
    path = _write(tmp_path / "odd.urdf", content)
    with pytest.raises(MeshError, match=re.escape(f"{str(path)!r}: {expected}")):
        read_description(path)


def test_a_missing_or_huge_object_file_is_refused(tmp_path):
    missing = tmp_path / "nowhere.urdf"
    with pytest.raises(MeshError, match=re.escape(f"{str(missing)!r}: object file does not exist")):
        load_object(missing)
    huge = _write(tmp_path / "huge.xml", "<mujoco>" + " " * (4 * 2**20) + "</mujoco>")
    with pytest.raises(MeshError, match="bytes, more than the limit of 4,194,304"):
        read_description(huge)


def test_a_mesh_the_file_names_that_cannot_be_loaded_names_both_files(tmp_path, urdf):
    (tmp_path / "meshes" / "box.dae").write_text("<COLLADA/>")
    path = _write(
        tmp_path / "dae.urdf", URDF.replace('meshes/box.obj" scale', 'meshes/box.dae" scale')
    )
    with pytest.raises(MeshError) as info:
        load_object(path)
    message = str(info.value)
    assert message.startswith(f"{str(path)!r}: link 'base_link' <visual> names a mesh that cannot")
    assert "has unsupported extension '.dae'" in message and "\n" not in message


# ------------------------------------------------------------------------------------------- CLI
def test_objects_show_says_where_the_mass_came_from(capsys, urdf):
    assert main(["objects", "show", str(urdf), "--decomposition", "hull", "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert (info["mass_kg"], info["mass_source"]) == (0.25, "file")
    assert info["mesh_file"] == str(urdf.parent / "meshes" / "box.obj")
    assert main(["objects", "show", str(urdf), "--decomposition", "hull"]) == 0
    text = capsys.readouterr().out
    assert "mass        0.25 kg (from the object's file)" in text
    assert f"mesh        {urdf.parent / 'meshes' / 'box.obj'}" in text
    assert main(["objects", "show", str(urdf), "--mass", "0.3", "--decomposition", "hull"]) == 0
    assert "mass        0.3 kg (--mass)" in capsys.readouterr().out
    assert main(["objects", "show", "box", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["mass_source"] == "density"


def test_describe_records_the_mass_source(urdf):
    assert describe(load_object(urdf, decomposition="hull"), max_poses=1)["mass_source"] == "file"


def test_simulate_on_a_urdf_prints_the_density_guess_as_one_warning_line(tmp_path, urdf):
    text = re.sub(r"<inertial>.*</inertial>", "", URDF, flags=re.DOTALL)
    path = _write(tmp_path / "guess.urdf", text)
    out = tmp_path / "db"
    done = subprocess.run(
        [sys.executable, "-m", "grasplens", "simulate", str(path), "--hypotheses", "20",
         "--workers", "1", "--decomposition", "hull", "--no-progress", "--out", str(out)],
        capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    lines = done.stderr.strip().splitlines()
    assert lines[0] == (
        "warning: object 'part' has no mass in its file; using density 500 kg/m^3 x volume = "
        f"{500 * 2 * np.prod(BOX):.4g} kg; pass --mass KG"
    )
    assert len(lines) == 2 and lines[1].startswith("20 trials simulated")
    inputs = json.loads((out / "run.json").read_text())["plan"]["inputs"]
    assert inputs[0]["role"] == "object file" and inputs[0]["mass_source"] == "density"


def test_a_centre_of_mass_outside_the_mesh_is_refused(tmp_path, urdf):
    path = _write(tmp_path / "far.urdf", URDF.replace('xyz="0.012 0.03 0.025"', 'xyz="12 30 25"'))
    with pytest.raises(MeshError) as info:
        load_object(path, decomposition="hull")
    message = str(info.value)
    assert message.startswith(
        f"{str(path)!r}: link 'base_link' <inertial> puts the centre of mass at (12, 30, 25) m, "
    )
    assert "outside the convex hull of the mesh" in message and "\n" not in message

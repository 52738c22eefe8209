"""User context files: a TOML file becomes the context it describes; every bad key is a one-line
error naming the file and the key; a run records the file by its absolute path."""

from __future__ import annotations

import hashlib
import os
import textwrap
from pathlib import Path

import numpy as np
import pytest

from grasplens.errors import ConfigError
from grasplens.geometry.se3 import SE3
from grasplens.runner import RunConfig
from grasplens.sim.context_files import (
    MAX_CONTEXT_FILE_BYTES,
    MAX_ELEMENTS,
    load_context_file,
    read_context_file,
    resolve_context,
)
from grasplens.sim.contexts import (
    DEFAULT_TABLE_FRICTION,
    LIFT_HEIGHT,
    Box,
    MeshElement,
    Placement,
    Plane,
    parse_context,
)

FULL = """
name = "beside_box"
gravity = 9.0
lift_height = 0.05
placement = { stable_pose = 1, support_height = 0.02 }

[[elements]]
type = "plane"
name = "floor"
pose = { position = [0, 0, 0.02] }

[[elements]]
type = "box"
name = "crate"
size = [0.03, 0.1, 0.06]
pose = { position = [0.12, 0.0, 0.08], rpy = [0.0, 0.0, 1.5707963267948966] }
friction = 0.5

[[elements]]
type = "mesh"
vertices = [[0, 0, 0], [0.1, 0, 0], [0, 0.1, 0], [0, 0, 0.1]]
faces = [[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]]
pose = { position = [-0.2, 0, 0.02], quaternion = [2, 0, 0, 0] }
"""


def _write(tmp_path: Path, text: str, name: str = "ctx.toml") -> Path:
    path = tmp_path / name
    path.write_text(textwrap.dedent(text))
    return path


def test_a_full_file_is_the_context_it_describes(tmp_path):
    path = _write(tmp_path, FULL)
    ctx = load_context_file(path)
    assert ctx.name == "beside_box" and ctx.gravity == 9.0 and ctx.lift_height == 0.05
    assert ctx.placement == Placement.resting(1, 0.02)
    floor, crate, mesh = ctx.elements
    assert floor == Plane("floor", SE3(pos=(0, 0, 0.02)), DEFAULT_TABLE_FRICTION)
    assert isinstance(crate, Box) and crate.half_extents == (0.03, 0.1, 0.06)
    assert crate.friction == 0.5
    # rpy: a quarter turn about z.
    np.testing.assert_allclose(crate.pose.quat, [np.sqrt(0.5), 0, 0, np.sqrt(0.5)], atol=1e-12)
    assert isinstance(mesh, MeshElement) and mesh.name == "mesh2"  # default: type + index
    assert mesh.pose.quat == (1.0, 0.0, 0.0, 0.0)  # normalised
    assert len(mesh.vertices) == 4 and len(mesh.faces) == 4


def test_defaults_are_gravity_a_free_object_and_no_elements(tmp_path):
    ctx = load_context_file(_write(tmp_path, 'name = "empty"'))
    assert (ctx.gravity, ctx.lift_height, ctx.elements) == (9.81, LIFT_HEIGHT, ())
    assert ctx.placement == Placement.free()
    at = load_context_file(
        _write(tmp_path, 'name = "at"\nplacement = { pose = { position = [0, 0, 0.3] } }')
    )
    assert at.placement == Placement.at(SE3(pos=(0.0, 0.0, 0.3)))


def test_rpy_turns_roll_then_pitch_then_yaw_about_the_world_axes(tmp_path):
    text = 'name = "r"\n[[elements]]\ntype = "box"\nsize = [1, 1, 1]\n'
    text += "pose = { rpy = [0.3, -0.4, 1.1] }"
    rot = load_context_file(_write(tmp_path, text)).elements[0].pose.rotation
    r, p, y = 0.3, -0.4, 1.1
    rx = np.array([[1, 0, 0], [0, np.cos(r), -np.sin(r)], [0, np.sin(r), np.cos(r)]])
    ry = np.array([[np.cos(p), 0, np.sin(p)], [0, 1, 0], [-np.sin(p), 0, np.cos(p)]])
    rz = np.array([[np.cos(y), -np.sin(y), 0], [np.sin(y), np.cos(y), 0], [0, 0, 1]])
    np.testing.assert_allclose(rot, rz @ ry @ rx, atol=1e-12)


def test_the_read_records_the_absolute_path_and_the_sha256_of_the_bytes(tmp_path, monkeypatch):
    path = _write(tmp_path, FULL)
    monkeypatch.chdir(tmp_path)
    read = read_context_file("ctx.toml")
    assert read.path == str(path.resolve())
    assert read.sha256 == hashlib.sha256(path.read_bytes()).hexdigest()
    assert read.context == load_context_file(path)


def test_a_context_value_is_a_file_or_a_built_in_name(tmp_path):
    path = _write(tmp_path, FULL)
    assert resolve_context(f" {path} ") == load_context_file(path)
    assert resolve_context(str(path), table_friction=0.9).elements[0].friction == 0.3  # its own
    built_in = resolve_context("bin:00", table_friction=0.9)
    assert built_in == parse_context("bin:0", table_friction=0.9)
    with pytest.raises(ConfigError, match=r"is a context file, not a name; read it with .*resolve"):
        parse_context(str(path))


def test_a_run_keeps_the_file_by_its_absolute_path_and_stores_its_name(tmp_path, monkeypatch):
    path = _write(tmp_path, FULL)
    monkeypatch.chdir(tmp_path)
    config = RunConfig(objects=("mug",), contexts=("free_float", "ctx.toml", "table:00"))
    assert config.contexts == ("free_float", str(path.resolve()), "table:0")
    assert config.context_names() == ("free_float", "beside_box", "table:0")
    assert config.context("beside_box") == load_context_file(path)
    assert config.context("ctx.toml") == load_context_file(path)
    again = RunConfig.from_dict(config.to_dict())
    assert again.contexts == config.contexts


def test_two_contexts_stored_under_one_name_are_refused(tmp_path):
    a = _write(tmp_path, 'name = "same"', "a.toml")
    b = _write(tmp_path, 'name = "same"', "b.toml")
    with pytest.raises(ConfigError, match=r"contexts '.*a.toml' and '.*b.toml' are both 'same'"):
        RunConfig(objects=("mug",), contexts=(str(a), os.fspath(b)))


# --- every error names the file and the key ---------------------------------------------------

BOX = '[[elements]]\ntype = "box"\nsize = [1, 1, 1]\n'
ERRORS = [
    # (what follows `name = "c"` in the file, the message after "'<path>': ")
    ("", None),
    ('gravity = -1', "gravity: expected m/s^2 from 0 to 100, got -1"),
    ('gravity = "9.81"', "gravity: expected m/s^2 from 0 to 100, got '9.81'"),
    ("gravity = true", "gravity: expected m/s^2 from 0 to 100, got True"),
    ("gravity = 1000", "gravity: expected m/s^2 from 0 to 100, got 1000"),
    ("gravity = nan", "gravity: expected m/s^2 from 0 to 100, got nan"),
    ("lift_height = 0", "lift_height: expected m in (0, 10], got 0"),
    ("lift_height = -0.1", "lift_height: expected m in (0, 10], got -0.1"),
    ("colour = 1", "colour: expected one of the keys name, gravity, lift_height, placement"),
    ('placement = "resting"', "placement: expected 'free' or a table with stable_pose"),
    ("placement = { support_height = 0.1 }", "placement: expected 'free' or a table with"),
    ("placement = { stable_pose = -1 }", "placement.stable_pose: expected a stable-pose index"),
    ("placement = { stable_pose = 1.5 }", "placement.stable_pose: expected a stable-pose index"),
    ("placement = { stable_pose = true }", "placement.stable_pose: expected a stable-pose index"),
    ("placement = { stable_pose = 0, support_height = 1e3 }",
     "placement.support_height: expected the support's top z (m) within ±100, got 1000.0"),
    ("placement = { stable_pose = 0, pose = {} }",
     "placement: expected pose alone (no stable_pose, support_height)"),
    ("placement = { index = 0 }", "placement.index: expected one of the keys stable_pose"),
    ('elements = "box"', "elements: expected a list of up to 64 [[elements]] tables, got 'box'"),
    ("elements = [1]", "elements[0]: expected a table with type = 'plane', 'box' or 'mesh', got 1"),
    ('[[elements]]\ntype = "cone"',
     "elements[0].type: expected 'plane', 'box' or 'mesh', got 'cone'"),
    ("[[elements]]\nname = 'x'", "elements[0].type: expected 'plane', 'box' or 'mesh', got None"),
    ('[[elements]]\ntype = "plane"\nsize = [1, 1, 1]',
     "elements[0].size: expected one of the keys type, name, pose, friction (unknown key)"),
    ('[[elements]]\ntype = "plane"\nname = "2nd"',
     "elements[0].name: expected a letter, then up to 63 letters, digits, '_' or '-', got '2nd'"),
    ('[[elements]]\ntype = "plane"\nname = "object_geom0"',
     "elements[0].name: expected a name not starting with 'object'"),
    ('[[elements]]\ntype = "plane"\nname = "a"\n[[elements]]\ntype = "plane"\nname = "a"',
     "elements[1].name: expected a name no earlier element has, got 'a'"),
    ('[[elements]]\ntype = "plane"\npose = [0, 0, 0]',
     "elements[0].pose: expected a table {position = [x, y, z], quaternion or rpy}, got [0, 0, 0]"),
    ('[[elements]]\ntype = "plane"\npose = { pos = [0, 0, 0] }',
     "elements[0].pose.pos: expected one of the keys position, quaternion, rpy (unknown key)"),
    ('[[elements]]\ntype = "plane"\npose = { position = [0, 0] }',
     "elements[0].pose.position: expected 3 numbers (m) within ±100, got [0, 0]"),
    ('[[elements]]\ntype = "plane"\npose = { position = [0, 0, 1e6] }',
     "elements[0].pose.position: expected 3 numbers (m) within ±100, got [0, 0, 1000000.0]"),
    ('[[elements]]\ntype = "plane"\npose = { quaternion = [0, 0, 0, 0] }',
     "elements[0].pose.quaternion: expected 4 numbers w, x, y, z, not all 0"),
    ('[[elements]]\ntype = "plane"\npose = { quaternion = [1, 0, 0] }',
     "elements[0].pose.quaternion: expected 4 numbers w, x, y, z, not all 0, got [1, 0, 0]"),
    ('[[elements]]\ntype = "plane"\npose = { rpy = [0, "x", 0] }',
     "elements[0].pose.rpy: expected 3 angles (rad): roll, pitch, yaw, got [0, 'x', 0]"),
    ('[[elements]]\ntype = "plane"\npose = { rpy = [0, 0, 0], quaternion = [1, 0, 0, 0] }',
     "elements[0].pose: expected either quaternion or rpy, not both"),
    ('[[elements]]\ntype = "plane"\nfriction = -0.1',
     "elements[0].friction: expected a sliding friction from 0 to 10, got -0.1"),
    ('[[elements]]\ntype = "plane"\nfriction = true',
     "elements[0].friction: expected a sliding friction from 0 to 10, got True"),
    ('[[elements]]\ntype = "box"',
     "elements[0].size: expected 3 positive numbers (half-extents, m)"),
    (BOX + '[[elements]]\ntype = "box"\nsize = [0.1, -1]',
     "elements[1].size: expected 3 positive numbers (half-extents, m), got [0.1, -1]"),
    ('[[elements]]\ntype = "box"\nsize = [0.1, 0, 0.1]',
     "elements[0].size: expected 3 positive numbers (half-extents, m), got [0.1, 0, 0.1]"),
    ('[[elements]]\ntype = "mesh"', "elements[0].vertices: expected 4 to 10,000 points"),
    ('[[elements]]\ntype = "mesh"\nvertices = [[0, 0, 0]]',
     "elements[0].vertices: expected 4 to 10,000 points [x, y, z] (m) within ±100, got "
     "[[0, 0, 0]]"),
    ('[[elements]]\ntype = "mesh"\nvertices = [[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0]]',
     "elements[0].vertices[3]: expected 3 numbers (m), got [0, 0]"),
    ('[[elements]]\ntype = "mesh"\nvertices = [[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]]',
     "elements[0]: mesh 'mesh0': vertices are coplanar"),
    ('[[elements]]\ntype = "mesh"\nvertices = [[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]]\n'
     "faces = [[0, 1, 4]]", "elements[0].faces[0]: expected 3 vertex indices from 0 to 3, got"),
    ('[[elements]]\ntype = "mesh"\nvertices = [[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]]\n'
     "faces = 3", "elements[0].faces: expected a list of [i, j, k] vertex indices, got 3"),
]  # fmt: skip


@pytest.mark.parametrize(("body", "message"), [e for e in ERRORS if e[1]])
def test_every_bad_key_is_one_line_naming_the_file_and_the_key(tmp_path, body, message):
    path = _write(tmp_path, 'name = "c"\n' + body)
    with pytest.raises(ConfigError) as info:
        load_context_file(path)
    text = str(info.value)
    assert text.startswith(f"{str(path)!r}: {message}"), text
    assert "\n" not in text


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("gravity = 1", "name: expected the context's name (stored with its trials)"),
        ('name = "__import__(\'os\')"', "name: expected a letter, then up to 63 letters"),
        ('name = "table:0"', "name: expected a letter, then up to 63 letters"),
        ('name = "bin"', "name: expected a name that is not a built-in context kind (free_float, "
                         "table, bin, shelf), got 'bin'"),
        ("name = ", "(file): expected a UTF-8 TOML file (Invalid value"),
    ],
)  # fmt: skip
def test_the_name_is_required_and_not_a_built_in_kind(tmp_path, text, message):
    path = _write(tmp_path, text)
    with pytest.raises(ConfigError) as info:
        load_context_file(path)
    assert str(info.value).startswith(f"{str(path)!r}: {message}"), str(info.value)


def test_too_many_elements_are_refused(tmp_path):
    path = _write(tmp_path, 'name = "c"\n' + '[[elements]]\ntype = "plane"\n' * (MAX_ELEMENTS + 1))
    with pytest.raises(ConfigError, match=r"elements: expected a list of up to 64"):
        load_context_file(path)


def test_files_that_are_not_small_utf8_toml_are_refused(tmp_path):
    big = tmp_path / "big.toml"
    big.write_bytes(b"#" * (MAX_CONTEXT_FILE_BYTES + 1))
    with pytest.raises(ConfigError, match=r"'.*big.toml': \(file\): expected at most 1,048,576"):
        load_context_file(big)
    latin = tmp_path / "latin.toml"
    latin.write_bytes(b'name = "caf\xe9"')
    with pytest.raises(ConfigError, match=r"'.*latin.toml': \(file\): expected a UTF-8 TOML"):
        load_context_file(latin)
    with pytest.raises(ConfigError, match=r"cannot read context file '.*missing.toml': .*; exp"):
        load_context_file(tmp_path / "missing.toml")
    with pytest.raises(ConfigError, match=r"cannot read context file"):
        resolve_context(str(tmp_path / "missing.toml"))

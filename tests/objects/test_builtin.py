"""Built-in objects: shapes, sizes, primitive collision parts, spec errors."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest
from numpy.testing import assert_allclose

from grasplens.errors import ConfigError, MeshError
from grasplens.geometry.se3 import quat_to_matrix
from grasplens.objects import (
    BUILTIN_DESCRIPTIONS,
    BUILTIN_OBJECTS,
    CollisionPart,
    describe,
    load_object,
)
from grasplens.objects.builtin import MUG, MugSize, builtin_geometry, mug_mesh

JAW_OPENING_M = 0.068  # the parallel jaw's largest opening (PG 70-like)


@pytest.fixture(scope="module")
def mug():
    return load_object("mug")


def _distance_to_part(points, part):
    """Distance (m) from points (n, 3), object frame, to the solid of a primitive part."""
    local = (points - np.array(part.pos)) @ quat_to_matrix(np.array(part.quat))
    if part.kind == "box":
        return np.linalg.norm(np.maximum(np.abs(local) - np.array(part.size), 0.0), axis=1)
    if part.kind == "sphere":
        return np.maximum(np.linalg.norm(local, axis=1) - part.size[0], 0.0)
    radius, half = part.size
    if part.kind == "capsule":
        axial = np.clip(local[:, 2], -half, half)
        return np.maximum(np.linalg.norm(local - np.outer(axial, [0, 0, 1]), axis=1) - radius, 0)
    radial = np.maximum(np.linalg.norm(local[:, :2], axis=1) - radius, 0.0)
    return np.hypot(radial, np.maximum(np.abs(local[:, 2]) - half, 0.0))


def _distance_to_parts(points, parts):
    return np.min([_distance_to_part(points, p) for p in parts], axis=0)


@pytest.mark.parametrize("name", BUILTIN_OBJECTS)
def test_every_builtin_is_a_closed_solid_centred_on_its_bounding_box(name):
    obj = load_object(name)
    assert obj.mesh.is_watertight and obj.volume > 0
    assert_allclose(obj.mesh.bounds.mean(axis=0), 0.0, atol=1e-6)
    assert obj.name == name and BUILTIN_DESCRIPTIONS[name]
    assert all(p.kind != "mesh" for p in obj.parts)  # primitives only: fast collisions


@pytest.mark.parametrize(
    ("name", "kind", "size", "extents"),
    [
        ("box", "box", (0.025, 0.075, 0.1), (0.05, 0.15, 0.2)),
        ("cylinder", "cylinder", (0.03, 0.06), (0.06, 0.06, 0.12)),
        ("sphere", "sphere", (0.03,), (0.06, 0.06, 0.06)),
    ],
)
def test_simple_builtins_collide_as_one_matching_primitive(name, kind, size, extents):
    obj = load_object(name)
    assert [(p.kind, p.size, p.pos) for p in obj.parts] == [(kind, size, (0.0, 0.0, 0.0))]
    assert_allclose(obj.extents, extents, atol=1e-3)
    assert_allclose(obj.com, 0.0, atol=1e-9)


def test_default_box_fits_the_jaw_across_its_thinnest_side():
    assert load_object("box").extents.min() < JAW_OPENING_M - 0.01


@pytest.mark.parametrize(
    ("spec", "extents", "source"),
    [
        ("box:0.12x0.12x0.12", (0.12, 0.12, 0.12), "box:0.12x0.12x0.12"),
        ("Box: 0.1 x 0.2 x 0.3", (0.1, 0.2, 0.3), "box:0.1x0.2x0.3"),
        ("cylinder:0.03x0.10", (0.06, 0.06, 0.1), "cylinder:0.03x0.1"),
        ("sphere:0.02", (0.04, 0.04, 0.04), "sphere:0.02"),
    ],
)
def test_size_syntax_sets_the_dimensions(spec, extents, source):
    obj = load_object(spec)
    assert_allclose(obj.extents, extents, atol=2e-4)
    assert obj.source == source


@pytest.mark.parametrize(
    ("spec", "expected"),
    [
        ("box:0.1x0.2", r"'box:0\.1x0\.2' is not valid; expected 'box:<x>x<y>x<z>.*0\.05x0\.15"),
        ("cylinder:abc", r"'cylinder:abc' is not valid; expected 'cylinder:<radius>x<height>"),
        ("sphere:-0.1", r"'sphere:-0\.1' is not valid; expected 'sphere:<radius>"),
        ("mug:0.1", r"'mug:0\.1' is not valid; expected 'mug' \(it takes no size\)"),
    ],
)
def test_bad_size_syntax_shows_the_expected_form(spec, expected):
    with pytest.raises(ConfigError, match=expected):
        load_object(spec)


def test_zero_size_is_refused():
    with pytest.raises(ConfigError, match=r"'sphere:0' has a size that is not positive"):
        load_object("sphere:0")


@pytest.mark.parametrize(
    ("load", "name", "message"),
    [
        (load_object, "teapot", r"'teapot' is neither a built-in \(box, cylinder"),
        # load_object sends a sized name it does not know to the mesh loader; builtin_geometry
        # itself must refuse it.
        (builtin_geometry, "teapot:0.1", r"object 'teapot:0\.1' is not a built-in; expected one"),
    ],
    ids=["load_object", "builtin_geometry"],
)
def test_unknown_name_lists_the_builtins(load, name, message):
    with pytest.raises(ConfigError, match=message) as info:
        load(name)
    assert all(builtin in str(info.value) for builtin in BUILTIN_OBJECTS)


def test_a_mug_with_a_zero_size_handle_is_refused_naming_its_size():
    size = MugSize(handle_tube=0.0)  # a torus without a tube has no volume for the boolean
    expected = f"cannot build a mug of {size} with manifold3d: "
    with pytest.raises(MeshError, match=re.escape(expected) + ".*expected positive sizes"):
        mug_mesh(size)


def test_mug_is_hollow_with_a_closed_bottom_and_a_handle(mug):
    # The cup's axis is one radius in from the bounding box's -x side.
    shift = np.array([mug.mesh.bounds[0, 0] + MUG.radius, 0.0, 0.0])
    inside_cup = np.array([0.0, 0.0, 0.0]) + shift
    bottom = np.array([0.0, 0.0, -MUG.height / 2 + MUG.bottom / 2]) + shift
    wall = np.array([MUG.radius - MUG.wall / 2, 0.0, 0.0]) + shift
    handle = np.array([MUG.radius + MUG.handle_radius, 0.0, 0.0]) + shift
    hole = np.array([MUG.radius + MUG.handle_radius / 2, 0.0, 0.0]) + shift
    contains = mug.mesh.contains(np.array([inside_cup, bottom, wall, handle, hole]))
    assert contains.tolist() == [False, True, True, True, False]
    assert_allclose(mug.extents, (0.114, 0.08, 0.095), atol=1e-4)


def test_mug_primitives_follow_its_surface(mug):
    points, _ = mug.mesh.sample(2000, return_index=True, seed=0)
    # Every surface point lies on or within 2 mm of a primitive (the wall is a polygon of boxes).
    assert _distance_to_parts(points, mug.parts).max() < 2e-3
    # And primitives do not fill the cavity.
    axis_x = mug.mesh.bounds[0, 0] + MUG.radius
    cavity = np.array([[axis_x, 0.0, z] for z in (0.0, 0.03)])
    assert _distance_to_parts(cavity, mug.parts).min() > 0.03
    assert {p.kind for p in mug.parts} == {"box", "cylinder", "capsule"}


def test_describe_is_json_with_plain_numbers(mug):
    summary = describe(mug)
    text = json.dumps(summary)
    assert json.loads(text) == summary
    assert summary["name"] == "mug" and summary["n_convex_parts"] == 0
    assert summary["n_collision_parts"] == len(mug.parts)
    assert 1 <= len(summary["stable_poses"]) <= 8
    assert summary["stable_poses"][0]["index"] == 0


@pytest.mark.parametrize(
    ("kwargs", "expected"),
    [
        ({"kind": "cone", "size": (1.0,)}, r"kind 'cone' is unknown; expected one of \['box'"),
        (
            {"kind": "box", "size": (0.1, 0.1)},
            r"'box' has size \(0\.1, 0\.1\); expected 3 positive",
        ),
        ({"kind": "mesh"}, r"'mesh': vertices and faces are required"),
    ],
)
def test_collision_part_checks_its_fields(kwargs, expected):
    with pytest.raises(ConfigError, match=expected):
        CollisionPart(**kwargs)


def test_collision_parts_are_hashable_values():
    a = CollisionPart("sphere", (0.01,), (0, 0, 0), (-1, 0, 0, 0))
    assert a == CollisionPart("sphere", (0.01,)) and hash(a) == hash(
        CollisionPart("sphere", (0.01,))
    )


@pytest.mark.parametrize("name", ["triangle", "star", "blob", "zigzag"])
def test_planar_shapes_weigh_what_their_descriptions_say_and_less_than_solid_pla(name):
    from grasplens.objects.builtin import PLA_DENSITY, PLANAR_MASSES

    obj = load_object(name)
    assert_allclose(obj.mass, PLANAR_MASSES[name], rtol=0.01)
    grams = float(re.search(r"(\d+(?:\.\d)?) g\b", BUILTIN_DESCRIPTIONS[name]).group(1))
    assert_allclose(obj.mass * 1000, grams, atol=0.5)
    # A 3D-printed shape cannot be heavier than printed solid.
    assert obj.mass < PLA_DENSITY * obj.mesh.volume


@pytest.mark.parametrize(
    ("spec", "shown"),
    [("box:1e-9x0.1x0.1", "1e-09"), ("box:1e300x0.1x0.1", "1e+300"), ("sphere:50", "50"),
     ("cylinder:0.03x0.0001", "0.0001")],
)  # fmt: skip
def test_a_builtin_size_outside_half_a_millimetre_to_2_m_is_refused_naming_it(spec, shown):
    with pytest.raises(ConfigError) as info:
        builtin_geometry(spec)
    assert str(info.value).startswith(f"object spec {spec!r} has size {shown} m; expected")
    assert "sizes from 0.0005 to 2 m" in str(info.value)


def test_a_builtin_wider_than_2_m_is_refused_with_its_extent():
    # Each size is allowed, but a sphere of radius 1.5 m is 3 m across.
    with pytest.raises(ConfigError, match=r"'sphere:1\.5' is 3 m across; expected at most 2 m"):
        builtin_geometry("sphere:1.5")


def test_the_smallest_and_largest_builtin_sizes_build():
    assert builtin_geometry("box:0.0005x0.1x0.1").spec == "box:0.0005x0.1x0.1"
    assert builtin_geometry("sphere:1").spec == "sphere:1"

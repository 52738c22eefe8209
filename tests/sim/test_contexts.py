"""Simulation contexts: the CLI's names parse to the worlds they promise (as data), bad names
and bad elements are refused naming the context, the element and the field."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from grasplens.errors import ConfigError, GraspLensError
from grasplens.geometry.se3 import SE3
from grasplens.sim import contexts as contexts_module
from grasplens.sim.contexts import (
    BIN_CLEARANCE,
    BIN_WALL_HEIGHT,
    BIN_WALL_THICKNESS,
    CONTEXT_KINDS,
    DEFAULT_TABLE_FRICTION,
    LIFT_HEIGHT,
    SHELF_BOARD_THICKNESS,
    SHELF_CLEARANCE,
    SHELF_LIFT_HEIGHT,
    Box,
    Context,
    FittedBox,
    MeshElement,
    Placement,
    Plane,
    canonical_context_name,
    is_context_file,
    parse_context,
)

TETRAHEDRON = ((0.0, 0.0, 0.0), (0.1, 0.0, 0.0), (0.0, 0.1, 0.0), (0.0, 0.0, 0.1))
# A resting object's world bounding box: x -0.02..0.04, y -0.03..0.03, z 0..0.1 (m).
BOUNDS = np.array([[-0.02, -0.03, 0.0], [0.04, 0.03, 0.1]])


def test_free_float_has_no_gravity_no_elements_and_a_free_object():
    ctx = parse_context("free_float")
    assert ctx.name == "free_float"
    assert ctx.gravity == 0.0
    assert ctx.elements == ()
    assert ctx.placement == Placement.free() and ctx.placement.kind == "free"
    assert ctx.lift_height == LIFT_HEIGHT


@pytest.mark.parametrize("index", [0, 3, 12])
def test_table_k_rests_the_object_in_stable_pose_k_on_a_plane_under_gravity(index):
    ctx = parse_context(f"table:{index}")
    assert ctx.name == f"table:{index}"
    assert math.isclose(ctx.gravity, 9.81, rel_tol=0, abs_tol=1e-12)
    assert ctx.elements == (Plane("table", SE3(), DEFAULT_TABLE_FRICTION),)
    assert ctx.placement == Placement.resting(index)
    assert ctx.placement.support_height == 0.0


def test_table_friction_is_the_friction_of_every_element_of_a_built_in_kind():
    for name in ("table:1", "bin:0", "shelf:2"):
        ctx = parse_context(name, table_friction=0.7)
        assert {e.friction for e in ctx.elements} == {0.7}
    assert parse_context("free_float", table_friction=0.7).elements == ()


def test_bin_k_is_a_floor_and_four_walls_fitted_around_the_object():
    ctx = parse_context("bin:1")
    assert ctx.name == "bin:1" and ctx.placement == Placement.resting(1)
    assert ctx.gravity == pytest.approx(9.81, abs=1e-12)
    assert [type(e) for e in ctx.elements] == [Plane, *[FittedBox] * 4]
    floor, *walls = ctx.resolve_elements(BOUNDS)
    assert floor == Plane("floor")
    low, high = BOUNDS
    for wall in walls:
        centre, half = np.array(wall.pose.pos), np.array(wall.half_extents)
        lo, hi = centre - half, centre + half
        np.testing.assert_allclose([lo[2], hi[2]], [0.0, BIN_WALL_HEIGHT], atol=1e-12)
        assert wall.pose.quat == (1.0, 0.0, 0.0, 0.0)
        # Each wall stands BIN_CLEARANCE outside the footprint on one side, thick as documented.
        gaps = np.concatenate([low[:2] - hi[:2], lo[:2] - high[:2]])
        assert np.isclose(gaps, BIN_CLEARANCE, atol=1e-12).sum() == 1
        assert np.isclose(np.sort(2 * half[:2])[0], BIN_WALL_THICKNESS, atol=1e-12)
    # Together they enclose the footprint: every side of it has a wall.
    sides = {w.name for w in walls}
    assert sides == {"wall_x_low", "wall_x_high", "wall_y_low", "wall_y_high"}


def test_shelf_k_has_a_board_above_the_object_at_the_clearance():
    ctx = parse_context("shelf:0")
    assert ctx.lift_height == SHELF_LIFT_HEIGHT < SHELF_CLEARANCE
    support, board = ctx.resolve_elements(BOUNDS)
    assert support == Plane("shelf")
    centre, half = np.array(board.pose.pos), np.array(board.half_extents)
    np.testing.assert_allclose(centre[2] - half[2], BOUNDS[1, 2] + SHELF_CLEARANCE, atol=1e-12)
    np.testing.assert_allclose(2 * half[2], SHELF_BOARD_THICKNESS, atol=1e-12)
    # The board covers the whole footprint (and more), so anything from above meets it.
    assert np.all(centre[:2] - half[:2] < BOUNDS[0, :2])
    assert np.all(centre[:2] + half[:2] > BOUNDS[1, :2])


@pytest.mark.parametrize(
    ("text", "canonical"),
    [
        ("  free_float ", "free_float"),
        ("table:03", "table:3"),
        ("bin:00", "bin:0"),
        (" shelf:01", "shelf:1"),
    ],
)
def test_names_are_canonical(text, canonical):
    assert parse_context(text).name == canonical
    assert canonical_context_name(text) == canonical
    assert parse_context(text) == parse_context(canonical)


def test_contexts_are_frozen_values():
    ctx = parse_context("bin:0")
    assert ctx == parse_context("bin:0")
    assert hash(ctx) == hash(parse_context("bin:0"))
    with pytest.raises(dataclasses.FrozenInstanceError):
        ctx.gravity = 0.0  # type: ignore[misc]
    assert dataclasses.replace(ctx, lift_height=0.05).lift_height == 0.05


def test_user_contexts_are_built_from_elements():
    ctx = Context(
        "moon_crate",
        gravity=1.62,
        elements=[
            Plane("ground", friction=0.0),
            Box("crate", (0.05, 0.1, 0.05), SE3(pos=(0.12, 0.0, 0.05)), friction=0.4),
            MeshElement("rock", TETRAHEDRON, pose=SE3(pos=(-0.2, 0.0, 0.0))),
        ],
        placement=Placement.at(SE3(pos=(0.0, 0.0, 0.1))),
    )
    assert isinstance(ctx.elements, tuple) and len(ctx.elements) == 3
    assert ctx.resolve_elements() == ctx.elements  # nothing to fit
    assert not ctx.fitted
    assert "box 'crate' 0.1 × 0.2 × 0.1 m (friction 0.4)" in ctx.describe()
    assert "gravity 1.62 m/s²" in ctx.describe()


def test_a_new_kind_is_one_function_registered_in_the_lookup_table(monkeypatch):
    def wall(arg, friction):
        k = int(arg)
        fitted = FittedBox("wall", (("high", 0.01), ("high", 0.02)), (("low", -1), ("high", 1)),
                           (("world", 0), ("high", 0.1)), friction)  # fmt: skip
        return Context(f"wall:{k}", 9.81, (Plane("floor"), fitted), Placement.resting(k))

    kind = contexts_module.ContextKind(wall, "wall:K", "beside a wall")
    monkeypatch.setitem(CONTEXT_KINDS, "wall", kind)
    ctx = parse_context("wall:0")
    assert ctx.name == "wall:0" and ctx.fitted
    with pytest.raises(ConfigError, match="wall:K"):
        parse_context("nowhere")


def test_context_files_are_told_by_their_suffix():
    assert is_context_file("ctx.toml") and is_context_file(" dir/Ctx.TOML ")
    assert not is_context_file("table:0") and not is_context_file(3)


def test_errors_are_config_errors():
    assert issubclass(ConfigError, GraspLensError)


# --- bad names -------------------------------------------------------------------------------


@pytest.mark.parametrize("text", ["nowhere", "Table:0", "tabletop:1", "bins:0"])
def test_unknown_kind_is_refused_naming_it_and_the_choices(text):
    with pytest.raises(ConfigError, match="unknown context") as info:
        parse_context(text)
    assert repr(text) in str(info.value)
    assert "free_float, table:K, bin:K, shelf:K" in str(info.value)
    assert ".toml" in str(info.value)


def test_a_name_that_is_not_a_string_is_refused():
    with pytest.raises(ConfigError, match="is not a name; expected e.g. 'free_float'"):
        parse_context(0)  # type: ignore[arg-type]


@pytest.mark.parametrize("kind", ["table", "bin", "shelf"])
def test_a_kind_without_index_is_refused(kind):
    with pytest.raises(ConfigError, match="needs a stable-pose index") as info:
        parse_context(kind)
    assert f"'{kind}'" in str(info.value)
    assert f"'{kind}:0'" in str(info.value)


@pytest.mark.parametrize("kind", ["table", "bin", "shelf"])
@pytest.mark.parametrize("arg", ["x", "-1", "1.5", "", "\u0660"])  # \u0660: Arabic-Indic zero
def test_a_kind_with_a_bad_index_is_refused_naming_it(kind, arg):
    text = f"{kind}:{arg}"
    with pytest.raises(ConfigError, match="needs a stable-pose index") as info:
        parse_context(text)
    assert repr(text) in str(info.value)


@pytest.mark.parametrize("text", ["free_float:1", "free_float:"])
def test_free_float_takes_no_argument(text):
    with pytest.raises(ConfigError, match="takes no argument") as info:
        parse_context(text)
    assert repr(text) in str(info.value)
    assert "write 'free_float'" in str(info.value)


# --- bad contexts ----------------------------------------------------------------------------


@pytest.mark.parametrize("gravity", [-9.81, math.nan, math.inf])
def test_bad_gravity_is_refused_naming_it(gravity):
    with pytest.raises(ConfigError, match="expected >= 0") as info:
        Context("mine", gravity=gravity)
    assert f"context 'mine': gravity={gravity}" in str(info.value)


@pytest.mark.parametrize("height", [0.0, -0.1, math.nan, math.inf])
def test_a_lift_that_is_not_a_positive_distance_is_refused_naming_it(height):
    with pytest.raises(ConfigError, match="expected a positive distance") as info:
        Context("mine", lift_height=height)
    assert f"'mine': lift_height={height} m" in str(info.value)


@pytest.mark.parametrize("name", ["", " padded ", None])
def test_a_context_needs_a_name(name):
    with pytest.raises(ConfigError, match="expected a non-empty name"):
        Context(name)  # type: ignore[arg-type]


def test_elements_must_be_elements_with_distinct_names():
    with pytest.raises(ConfigError, match=r"context 'mine': elements\[1\] is 'wall'; expected a"):
        Context("mine", elements=(Plane("floor"), "wall"))  # type: ignore[arg-type]
    with pytest.raises(ConfigError, match=r"elements=.*; expected a tuple of Plane, Box"):
        Context("mine", elements=Plane("floor"))  # type: ignore[arg-type]
    with pytest.raises(ConfigError, match=r"'mine': elements\[1\] is named 'a' like an earlier"):
        Context("mine", elements=(Plane("a"), Box("a", (1, 1, 1))))


def test_placement_must_be_a_placement():
    with pytest.raises(ConfigError, match=r"context 'mine': placement=0; expected a Placement"):
        Context("mine", placement=0)  # type: ignore[arg-type]


def test_fitted_elements_need_the_object_bounds():
    with pytest.raises(ConfigError, match="'bin:0' fits elements around the object; expected"):
        parse_context("bin:0").resolve_elements()


# --- bad elements ----------------------------------------------------------------------------


@pytest.mark.parametrize("name", ["", "2walls", "wall one", "w" * 65, None, "wall:0"])
def test_element_names_are_geom_names(name):
    with pytest.raises(ConfigError, match=r"plane name .*; expected a letter, then up to 63"):
        Plane(name)  # type: ignore[arg-type]


def test_element_names_may_not_take_the_objects_geom_names():
    with pytest.raises(ConfigError, match="box name 'object_geom0' starts with 'object'"):
        Box("object_geom0", (1, 1, 1))


@pytest.mark.parametrize("friction", [-0.1, math.nan, math.inf, "0.3", True])
def test_bad_friction_is_refused_naming_the_element(friction):
    with pytest.raises(ConfigError, match=r"plane 'floor': friction=.*; expected a number >= 0"):
        Plane("floor", friction=friction)  # type: ignore[arg-type]


def test_a_pose_must_be_an_se3():
    with pytest.raises(ConfigError, match=r"box 'b': pose=\(0, 0, 0\); expected an SE3"):
        Box("b", (1, 1, 1), pose=(0, 0, 0))  # type: ignore[arg-type]


@pytest.mark.parametrize("half", [(0.1, -1.0, 0.1), (0.1, 0.1), (0.1, 0.0, 0.1), (1, math.nan, 1),
                                  (True, 1, 1), None])  # fmt: skip
def test_bad_box_half_extents_are_refused(half):
    with pytest.raises(ConfigError, match=r"box 'b': half_extents=.*expected 3 positive numbers"):
        Box("b", half)  # type: ignore[arg-type]


def test_box_half_extents_become_floats():
    assert Box("b", [1, 2, 3]).half_extents == (1.0, 2.0, 3.0)


def test_bad_mesh_elements_are_refused_naming_the_field():
    with pytest.raises(ConfigError, match=r"mesh 'm': vertices has shape \(3, 3\); expected"):
        MeshElement("m", TETRAHEDRON[:3])
    with pytest.raises(ConfigError, match=r"mesh 'm': vertices has shape \(4, 2\)"):
        MeshElement("m", tuple(v[:2] for v in TETRAHEDRON))  # type: ignore[arg-type]
    with pytest.raises(ConfigError, match="mesh 'm': vertices hold NaN or infinite values"):
        MeshElement("m", (*TETRAHEDRON[:3], (math.nan, 0.0, 0.0)))
    with pytest.raises(ConfigError, match="mesh 'm': vertices are coplanar"):
        MeshElement("m", (*TETRAHEDRON[:3], (0.1, 0.1, 0.0)))
    with pytest.raises(ConfigError, match=r"mesh 'm': faces has shape \(1, 2\); expected"):
        MeshElement("m", TETRAHEDRON, ((0, 1),))  # type: ignore[arg-type]
    with pytest.raises(ConfigError, match=r"mesh 'm': a face index is outside 0 \.\. 3"):
        MeshElement("m", TETRAHEDRON, ((0, 1, 4),))


@pytest.mark.parametrize(
    "x",
    [(("left", 0.0), ("high", 0.1)), (("low", 0.0),), (("low", math.nan), ("high", 0.1)),
     (("low", "0"), ("high", 0.1))],
)  # fmt: skip
def test_bad_fitted_box_sides_are_refused(x):
    with pytest.raises(ConfigError, match=r"fitted box 'f': x=.*; expected two sides"):
        FittedBox("f", x, (("low", 0), ("high", 0)), (("low", 0), ("high", 0)))


def test_a_fitted_box_whose_sides_cross_is_refused_when_resolved():
    flat = FittedBox("f", (("high", 0), ("low", 0)), (("low", 0), ("high", 0)),
                     (("low", 0), ("high", 0)))  # fmt: skip
    with pytest.raises(ConfigError, match="fitted box 'f': its sides .* expected each high side"):
        flat.resolve(BOUNDS)


def test_placements_hold_only_what_their_kind_needs():
    with pytest.raises(ConfigError, match="placement kind 'on'; expected one of free, stable_pose"):
        Placement("on")
    with pytest.raises(ConfigError, match="stable_pose=None; expected an index >= 0"):
        Placement("stable_pose")
    with pytest.raises(ConfigError, match=r"stable_pose=-1; expected an index >= 0"):
        Placement.resting(-1)
    with pytest.raises(ConfigError, match="placement 'free': stable_pose=0; expected None"):
        Placement("free", stable_pose=0)
    with pytest.raises(ConfigError, match="support_height=0.1; expected 0"):
        Placement("free", support_height=0.1)
    with pytest.raises(ConfigError, match=r"support_height=nan; expected a number"):
        Placement.resting(0, math.nan)
    with pytest.raises(ConfigError, match="placement 'pose': pose=None; expected an SE3"):
        Placement("pose")
    with pytest.raises(ConfigError, match="placement 'free': pose=.*; expected None"):
        Placement("free", pose=SE3())
    assert Placement.resting(2, 0.7).describe() == "in stable pose 2 on a support at z = 0.7 m"

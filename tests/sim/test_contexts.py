"""Simulation contexts: the CLI's names parse to the worlds they promise, bad ones are refused."""

from __future__ import annotations

import dataclasses
import math

import pytest

from grasplens.errors import ConfigError, GraspLensError
from grasplens.sim.contexts import (
    DEFAULT_TABLE_FRICTION,
    LIFT_HEIGHT,
    Context,
    parse_context,
)


def test_free_float_has_no_gravity_and_no_table():
    ctx = parse_context("free_float")
    assert ctx.name == "free_float"
    assert ctx.gravity == 0.0
    assert ctx.table is False
    assert ctx.stable_pose is None
    assert ctx.lift_height == LIFT_HEIGHT


@pytest.mark.parametrize("index", [0, 3, 12])
def test_table_k_rests_the_object_in_stable_pose_k_under_gravity(index):
    ctx = parse_context(f"table:{index}")
    assert ctx.name == f"table:{index}"
    assert math.isclose(ctx.gravity, 9.81, rel_tol=0, abs_tol=1e-12)
    assert ctx.table is True
    assert ctx.stable_pose == index
    assert ctx.table_friction == DEFAULT_TABLE_FRICTION


def test_table_friction_is_passed_through():
    assert parse_context("table:1", table_friction=0.7).table_friction == 0.7
    # Free floating has no table, so its friction stays the default.
    assert parse_context("free_float", table_friction=0.7).table_friction == DEFAULT_TABLE_FRICTION


def test_names_are_normalised():
    assert parse_context("  free_float ") == parse_context("free_float")
    assert parse_context("table:03").name == "table:3"


def test_contexts_are_frozen_values():
    ctx = parse_context("table:0")
    assert ctx == parse_context("table:0")
    with pytest.raises(dataclasses.FrozenInstanceError):
        ctx.gravity = 0.0  # type: ignore[misc]
    assert dataclasses.replace(ctx, table_friction=0.5).table_friction == 0.5


def test_user_contexts_can_be_built_directly():
    ctx = Context("moon_table", gravity=1.62, table=True, stable_pose=0, table_friction=0.0)
    assert ctx.gravity == 1.62
    assert ctx.table_friction == 0.0


def test_errors_are_config_errors():
    assert issubclass(ConfigError, GraspLensError)


@pytest.mark.parametrize("text", ["nowhere", "Table:0", "tabletop:1"])
def test_unknown_kind_is_refused_naming_it(text):
    with pytest.raises(ConfigError, match="unknown context") as info:
        parse_context(text)
    assert repr(text) in str(info.value)
    assert "free_float, table:K" in str(info.value)


def test_table_without_index_is_refused():
    with pytest.raises(ConfigError, match="needs a stable-pose index") as info:
        parse_context("table")
    assert "'table:" in str(info.value)
    assert "'table:0'" in str(info.value)


@pytest.mark.parametrize("text", ["table:x", "table:-1", "table:1.5", "table:"])
def test_table_with_a_bad_index_is_refused_naming_it(text):
    with pytest.raises(ConfigError, match="needs a stable-pose index") as info:
        parse_context(text)
    assert repr(text) in str(info.value)


@pytest.mark.parametrize("text", ["free_float:1", "free_float:"])
def test_free_float_takes_no_argument(text):
    with pytest.raises(ConfigError, match="takes no argument") as info:
        parse_context(text)
    assert repr(text) in str(info.value)
    assert "write 'free_float'" in str(info.value)


@pytest.mark.parametrize("gravity", [-9.81, math.nan, math.inf])
def test_bad_gravity_is_refused_naming_it(gravity):
    with pytest.raises(ConfigError, match="expected >= 0") as info:
        Context("mine", gravity=gravity)
    assert f"gravity={gravity}" in str(info.value)
    assert "'mine'" in str(info.value)


@pytest.mark.parametrize("friction", [-0.1, math.nan])
def test_bad_table_friction_is_refused_naming_it(friction):
    with pytest.raises(ConfigError, match="expected >= 0") as info:
        Context("mine", gravity=9.81, table=True, stable_pose=0, table_friction=friction)
    assert f"table friction {friction}" in str(info.value)
    assert "'mine'" in str(info.value)


@pytest.mark.parametrize("height", [0.0, -0.1, math.nan, math.inf])
def test_a_lift_that_is_not_a_positive_distance_is_refused_naming_it(height):
    with pytest.raises(ConfigError, match="expected a positive distance") as info:
        Context("mine", lift_height=height)
    assert f"'mine': lift_height={height} m" in str(info.value)


def test_table_context_without_stable_pose_is_refused():
    with pytest.raises(ConfigError, match="needs a stable pose index") as info:
        Context("my_table", gravity=9.81, table=True)
    assert "'my_table'" in str(info.value)

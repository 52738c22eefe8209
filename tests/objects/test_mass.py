"""Mass, centre of mass and inertia against hand-computed solids."""

from __future__ import annotations

import re

import numpy as np
import pytest
import trimesh
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose

from grasplens.errors import ConfigError, MeshError
from grasplens.objects import DEFAULT_DENSITY, load_object, mass_properties
from grasplens.objects.mass import DENSITY_RANGE


def _box_inertia(mass, a, b, c):
    return np.diag([b * b + c * c, a * a + c * c, a * a + b * b]) * mass / 12.0


def test_box_from_density_matches_the_formula():
    a, b, c = 0.12, 0.08, 0.04
    props = mass_properties(trimesh.creation.box(extents=(a, b, c)))
    mass = DEFAULT_DENSITY * a * b * c
    assert_allclose(props.mass, mass, rtol=1e-12)
    assert_allclose(props.volume, a * b * c, rtol=1e-12)
    assert_allclose(props.inertia, _box_inertia(mass, a, b, c), rtol=1e-9, atol=1e-15)


@settings(max_examples=25, deadline=None)
@given(
    extents=st.tuples(*[st.floats(0.005, 1.0)] * 3),
    mass=st.floats(0.01, 50.0),
    offset=st.tuples(*[st.floats(-0.5, 0.5)] * 3),
)
def test_explicit_mass_wins_and_inertia_is_about_the_com(extents, mass, offset):
    box = trimesh.creation.box(extents=extents)
    box.apply_translation(offset)
    props = mass_properties(box, mass=mass, density=1234.0)
    assert_allclose(props.mass, mass, rtol=1e-12)
    assert_allclose(props.com, offset, atol=1e-9)
    expected = _box_inertia(mass, *extents)
    assert_allclose(props.inertia, expected, rtol=1e-6, atol=1e-9 * expected.max())


def test_sphere_matches_two_fifths_m_r_squared():
    radius, mass = 0.035, 0.2
    props = mass_properties(trimesh.creation.icosphere(subdivisions=5, radius=radius), mass=mass)
    # The polyhedron is slightly smaller than the sphere it approximates.
    assert_allclose(props.inertia, np.eye(3) * 0.4 * mass * radius**2, rtol=3e-3, atol=1e-12)


def test_load_object_passes_mass_and_density_through():
    assert_allclose(load_object("box:0.1x0.1x0.1", density=1000.0).mass, 1.0, rtol=1e-12)
    assert_allclose(load_object("box:0.1x0.1x0.1", mass=0.3).mass, 0.3, rtol=1e-12)


@pytest.mark.parametrize("mass", [0.0, -1.0, float("nan"), float("inf")])
def test_non_positive_mass_is_refused_naming_the_value(mass):
    with pytest.raises(
        ConfigError, match=rf"mass {mass!r} is invalid; expected a finite value > 0"
    ):
        mass_properties(trimesh.creation.box(), mass=mass)


def test_non_numeric_mass_is_refused_naming_the_value():
    with pytest.raises(ConfigError, match=r"mass 'heavy' is not a number"):
        mass_properties(trimesh.creation.box(), mass="heavy")


def test_non_positive_density_is_refused_naming_the_value():
    with pytest.raises(ConfigError, match=r"density -5\.0 is invalid.*kg/m\^3"):
        load_object("sphere", density=-5.0)


def test_inside_out_mesh_is_refused():
    box = trimesh.creation.box()
    box.invert()
    with pytest.raises(MeshError, match=r"mesh volume -1 m\^3 is not positive"):
        mass_properties(box)


@pytest.mark.parametrize(
    ("density", "shown"), [(1e-300, "1e-300"), (0.5, "0.5"), (5e4, "50000.0"), (1e300, "1e+300")]
)
def test_a_density_outside_aerogel_to_osmium_is_refused_naming_it_and_the_bounds(density, shown):
    with pytest.raises(ConfigError) as info:
        load_object("box", density=density)
    message = str(info.value)
    assert message.startswith(f"object 'box': density {shown} kg/m^3 is outside 1 .. 22,600")
    assert "aerogels" in message and "osmium" in message


def test_the_density_bounds_themselves_are_accepted():
    low, high = DENSITY_RANGE
    assert load_object("box:0.1x0.1x0.1", density=low).mass == pytest.approx(low * 1e-3)
    assert load_object("box:0.1x0.1x0.1", density=high).mass == pytest.approx(high * 1e-3)


@pytest.mark.parametrize("mass", [1e-300, 5e-7, 2e4, 1e300])
def test_a_mass_outside_1_mg_to_10_t_is_refused_naming_it(mass):
    with pytest.raises(
        ConfigError, match=re.escape(f"mass {mass!r} kg is outside 1e-06 .. 10,000")
    ):
        mass_properties(trimesh.creation.box(extents=(0.1, 0.1, 0.1)), mass=mass)


def test_a_mass_from_density_outside_the_range_names_density_and_volume():
    # A 1 mm cube of a light foam weighs 5 ug: no mass MuJoCo's inertia checks accept.
    with pytest.raises(ConfigError) as info:
        load_object("box:0.001x0.001x0.001", density=5.0)
    message = str(info.value)
    assert message.startswith("object 'box:0.001x0.001x0.001': mass density 5 kg/m^3 x volume")
    assert "1e-09 m^3 = 5e-09 kg is outside 1e-06 .. 10,000 kg" in message

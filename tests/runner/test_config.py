"""A run's configuration refuses values that could only fail later, naming the value."""

from __future__ import annotations

import re

import pytest

from grasplens.errors import ConfigError
from grasplens.runner import Neighbourhood, RunConfig


@pytest.mark.parametrize(
    ("parents", "expected"),
    [
        ((3, -1), "parent ids [3, -1]; expected non-negative integers"),
        ((2.5,), "parent ids [2.5]; expected non-negative integers"),
    ],
)
def test_neighbourhood_parents_must_be_hypothesis_ids(parents, expected):
    with pytest.raises(ConfigError, match=re.escape(expected)):
        Neighbourhood(parents)


@pytest.mark.parametrize(
    ("field", "expected"),
    [
        ({"contexts": ()}, "a run needs at least one context"),
        ({"density": 0.0}, "density=0.0 kg/m^3; expected a positive number"),
        ({"density": float("nan")}, "density=nan kg/m^3; expected a positive number"),
        ({"sampler": "grid"}, "unknown sampler 'grid'; expected one of surface, top_down"),
    ],
)
def test_run_config_values_are_refused_naming_them(field, expected):
    with pytest.raises(ConfigError, match=re.escape(expected)):
        RunConfig(objects=("box",), **field)

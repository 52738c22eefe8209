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
        ({"density": 0.0}, "density 0.0 is invalid; expected a finite value > 0 kg/m^3"),
        ({"density": float("nan")}, "density nan is invalid; expected a finite value > 0"),
        ({"density": 1e-300}, "density 1e-300 kg/m^3 is outside 1 .. 22,600 kg/m^3"),
        ({"mass": 1e-300}, "mass 1e-300 kg is outside 1e-06 .. 10,000 kg"),
        ({"friction": 11.0}, "friction=11.0; expected a sliding friction coefficient from 0 to 10"),
        ({"table_friction": float("nan")}, "table_friction=nan; expected a sliding friction"),
        ({"sampler": "grid"}, "unknown sampler 'grid'; expected one of surface, top_down"),
    ],
)
def test_run_config_values_are_refused_naming_them(field, expected):
    with pytest.raises(ConfigError, match=re.escape(expected)):
        RunConfig(objects=("box",), **field)


@pytest.mark.parametrize(
    ("given", "stored"),
    [
        ((" table:00", "free_float "), ("table:0", "free_float")),
        (("table:007",), ("table:7",)),
        (("\ttable:1\n",), ("table:1",)),
    ],
)
def test_context_names_become_the_one_name_they_are_stored_under(given, stored):
    assert RunConfig(objects=("box",), contexts=given).contexts == stored


@pytest.mark.parametrize(
    ("contexts", "expected"),
    [
        (("table:\u0660",), "context 'table:\u0660' needs a stable-pose index"),  # Arabic-Indic 0
        (("table:\uff11",), "context 'table:\uff11' needs a stable-pose index"),  # fullwidth 1
        (("table:0", "table:00"), "contexts 'table:0' and 'table:00' are both 'table:0'"),
        (("free_float", " free_float"), "contexts 'free_float' and ' free_float' are both"),
        ((["table:0"],), "context ['table:0'] is not a name"),
    ],
)
def test_context_names_that_are_not_canonical_digits_or_repeat_are_refused(contexts, expected):
    with pytest.raises(ConfigError, match=re.escape(expected)):
        RunConfig(objects=("box",), contexts=contexts)


@pytest.mark.parametrize(
    ("field", "expected"),
    [
        (
            {"seed": 2**63},
            "seed=9,223,372,036,854,775,808 is outside 0 .. 9,223,372,036,854,775,807",
        ),
        ({"seed": -1}, "seed=-1 is outside 0 .. 9,223,372,036,854,775,807"),
        ({"seed": 1.5}, "seed=1.5; expected an integer from 0 to 9,223,372,036,854,775,807"),
        ({"seed": True}, "seed=True; expected an integer"),
        ({"hypotheses": 0}, "hypotheses=0 is outside 1 .. 1,000,000,000"),
        ({"hypotheses": 10**9 + 1}, "hypotheses=1,000,000,001 is outside 1 .. 1,000,000,000"),
        ({"objects": ("mug", "mug")}, "object 'mug' is given twice; give each object once"),
        ({"objects": (["mug"],)}, "object ['mug'] is not a name or path"),
    ],
)
def test_seed_hypotheses_and_objects_out_of_bounds_are_refused_before_any_work(field, expected):
    with pytest.raises(ConfigError, match=re.escape(expected)):
        RunConfig(**{"objects": ("box",), **field})


def test_the_largest_seed_is_accepted():
    assert RunConfig(objects=("box",), seed=2**63 - 1).seed == 2**63 - 1


def _stored(**changes):
    d = RunConfig(objects=("box",), contexts=("table:0",)).to_dict()
    d.update(changes)
    return d


def test_a_stored_configuration_reads_back_equal():
    config = RunConfig(objects=("box", "mug"), contexts=("table:0", "free_float"), seed=3)
    stored = config.to_dict()
    assert RunConfig.from_dict(stored).to_dict() == stored


@pytest.mark.parametrize(
    ("change", "expected"),
    [
        ({"sim": None}, "run configuration key 'sim' is None (NoneType); expected dict"),
        ({"hypotheses": "100"}, "key 'hypotheses' is '100' (str); expected int"),
        ({"seed": True}, "key 'seed' is True (bool); expected int"),
        ({"friction": [0.8]}, "key 'friction' is [0.8] (a list); expected int or float"),
        ({"objects": "box"}, "key 'objects' is 'box' (str); expected list"),
        ({"contexts": [0]}, "key 'contexts' is [0]; expected a list of names"),
        ({"sim": {"timestep": "fast"}}, "key 'sim.timestep' is 'fast'; expected a number"),
        ({"sim": {"warp": 9}}, "key 'sim.warp' is unknown; expected close_time_max"),
        ({"colour": "red"}, "run configuration has unknown keys ['colour']"),
    ],
)
def test_a_stored_configuration_with_wrong_contents_names_the_key(change, expected):
    with pytest.raises(ConfigError, match=re.escape(expected)):
        RunConfig.from_dict(_stored(**change))


def test_a_stored_configuration_missing_a_key_names_it():
    d = _stored()
    del d["sim"]
    with pytest.raises(ConfigError, match=re.escape("run configuration has no 'sim'")):
        RunConfig.from_dict(d)
    with pytest.raises(ConfigError, match="is a list; expected an object of settings"):
        RunConfig.from_dict([d])

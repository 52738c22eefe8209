"""Neighbourhood runs: perturbations of parent hypotheses, linked to them and reproducible."""

from __future__ import annotations

import numpy as np
import pytest

from grasplens.database import read
from grasplens.errors import ConfigError
from grasplens.objects import load_object
from grasplens.runner import Neighbourhood, RunConfig, simulate
from grasplens.sim import SurfaceSampler
from grasplens.sim.sampler import NeighbourhoodSampler

BASE = RunConfig(objects=("mug",), contexts=("free_float", "table:0"), hypotheses=300)


def test_without_noise_every_neighbour_repeats_its_parent(tmp_path):
    simulate(BASE, tmp_path / "base", workers=1)
    base = read(tmp_path / "base")
    parents = tuple(range(0, 300, 7))
    nb = BASE.with_neighbourhood(Neighbourhood(parents, k=2, translation=0.0, rotation=0.0))
    simulate(nb, tmp_path / "nb", workers=1)
    df = read(tmp_path / "nb")
    assert len(df) == len(parents) * 2 * 2
    assert sorted(df.parent_id.unique()) == list(parents)
    np.testing.assert_array_equal(df.hypothesis_id // 2, df.parent_id)
    merged = df.merge(base, left_on=["context", "parent_id"], right_on=["context", "hypothesis_id"])
    assert (merged.outcome_x == merged.outcome_y).all()
    np.testing.assert_allclose(merged.pos_x_x, merged.pos_x_y)


def test_perturbations_have_the_requested_spread():
    mesh = load_object("mug").mesh
    sampler = NeighbourhoodSampler(k=50, translation=0.004, rotation=0.03)
    ids = sampler.neighbour_ids(range(40))
    nb = sampler.sample(mesh, 5, ids)
    parents = SurfaceSampler().sample(mesh, 5, nb.parent_ids)
    shift = nb.pos - parents.pos
    np.testing.assert_allclose(shift.std(axis=0), 0.004, rtol=0.1)
    np.testing.assert_allclose(shift.mean(axis=0), 0.0, atol=3e-4)
    # Rotation angle between parent and neighbour: |rotvec| of a N(0, 0.03^2 I) vector,
    # whose mean is 0.03 * sqrt(8 / pi) (chi with 3 degrees of freedom).
    dots = np.abs(np.sum(nb.quat * parents.quat, axis=1)).clip(max=1.0)
    angles = 2 * np.arccos(dots)
    np.testing.assert_allclose(angles.mean(), 0.03 * np.sqrt(8 / np.pi), rtol=0.1)
    again = sampler.sample(mesh, 5, ids[::-1])
    np.testing.assert_array_equal(again.pos[::-1], nb.pos)  # reproducible from (seed, id)


def test_neighbourhood_configuration_errors():
    with pytest.raises(ConfigError, match="at least one parent"):
        Neighbourhood(())
    with pytest.raises(ConfigError, match="repeat an id"):
        Neighbourhood((1, 1))
    with pytest.raises(ConfigError, match="k=0"):
        Neighbourhood((1,), k=0)
    with pytest.raises(ConfigError, match="translation noise -1"):
        Neighbourhood((1,), translation=-1.0)
    with pytest.raises(
        ConfigError, match=r"k=10001 neighbours; expected an integer from 1 to 10,000"
    ):
        Neighbourhood((1,), k=10_001)
    with pytest.raises(
        ConfigError,
        match=r"translation noise 0\.5 m; expected a standard deviation from 0 to 0\.1 m",
    ):
        Neighbourhood((1,), translation=0.5)
    with pytest.raises(ConfigError, match=r"rotation noise nan rad; expected a standard devia"):
        Neighbourhood((1,), rotation=float("nan"))
    with pytest.raises(ConfigError, match="build it with RunConfig.with_neighbourhood"):
        RunConfig(objects=("mug",), hypotheses=5, neighbourhood=Neighbourhood((1,), k=2))


def test_run_json_round_trip_keeps_the_neighbourhood(tmp_path):
    nb = BASE.with_neighbourhood(Neighbourhood((4, 9), k=3))
    again = RunConfig.from_dict(nb.to_dict())
    assert again.neighbourhood == nb.neighbourhood
    assert again.to_dict() == nb.to_dict()
    assert nb.to_dict()["sampler_version"] >= 2

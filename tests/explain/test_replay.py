"""The replay behind explanation pictures (grasplens.runner.replay): a stored row, re-simulated,
is the stored trial; a row the run does not have is refused naming what it has."""

from __future__ import annotations

import re

import pytest

from grasplens.database import read
from grasplens.errors import ConfigError
from grasplens.runner import RunConfig, simulate
from grasplens.runner.replay import run_plan, stored_grasp
from grasplens.sim.trial import run_trial

CONFIG = RunConfig(objects=("mug",), contexts=("table:0",), hypotheses=300)


@pytest.fixture(scope="module")
def database(tmp_path_factory):
    out = tmp_path_factory.mktemp("replay") / "db"
    simulate(CONFIG, out, workers=1)
    return out


def test_a_stored_row_replays_its_stored_hypothesis_and_trial(database):
    rows = read(database)
    simulated = rows[~rows.outcome.isin(["collision", "object_collision"])]
    assert len(simulated) >= 8 and simulated.n_contacts.max() > 0
    for row in simulated.itertuples():
        grasp = stored_grasp(database, row.object, row.context, row.preshape, row.hypothesis_id)
        assert grasp.pose_obj_tcp.pos == (row.pos_x, row.pos_y, row.pos_z)
        assert grasp.pose_obj_tcp.quat == (row.quat_w, row.quat_x, row.quat_y, row.quat_z)
        result = run_trial(grasp.scene, grasp.pose_obj_tcp, grasp.preshape)
        assert (result.outcome, result.steps) == (row.outcome, row.steps)
        assert result.contact_force.tolist() == list(row.contact_force)


def test_the_plan_and_scene_are_built_once_per_database(database):
    first = stored_grasp(database, "mug", "table:0", "c0", 0)
    again = stored_grasp(database, "mug", "table:0", "c0", 1)
    assert run_plan(database) is first.plan is again.plan
    assert first.scene is again.scene


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (("box", "table:0", "c0", 0), "object 'box' is not in the run stored in"),
        (("mug", "free_float", "c0", 0), "context 'free_float' is not in this run"),
        (("mug", "table:0", "pinch", 0), "preshape 'pinch' is not in the run stored in"),
        (("mug", "table:0", "c0", -1), "hypothesis id -1 is negative; expected an id >= 0"),
    ],
)
def test_a_row_the_run_does_not_have_is_refused_naming_it(database, args, message):
    with pytest.raises(ConfigError, match=re.escape(message)):
        stored_grasp(database, *args)

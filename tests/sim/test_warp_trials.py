"""The trial protocol on MuJoCo Warp (Warp's CPU device here): the CPU engine's outcomes in the
large majority of trials, results that do not depend on the number of worlds, and clear errors
for what it cannot do."""

from __future__ import annotations

import sys
from collections import Counter

import mujoco
import numpy as np
import pytest

from grasplens.errors import ConfigError, SimulationError
from grasplens.runner import RunConfig
from grasplens.sim import warp_trials
from grasplens.sim.grip import squeeze
from grasplens.sim.trial import open_gripper_collision, run_trial_world, tcp_in_world

pytest.importorskip("mujoco_warp", reason="the warp backend needs 'pip install grasplens[gpu]'")

COLLISIONS = ("collision", "object_collision")


def _scene_and_poses(obj: str, context: str, gripper: str = "parallel_jaw", n: int = 300):
    """A compiled scene and the TCP poses (world frame) of its non-colliding hypotheses."""
    plan = RunConfig(objects=(obj,), contexts=(context,), gripper=gripper, hypotheses=n).resolve()
    scene = plan.build_scene(0, plan.contexts[0].name)
    preshape = plan.preshapes[0]
    hypotheses = plan.make_sampler(scene.pose_world_obj).sample(
        plan.objects[0].surface, 3, np.arange(n)
    )
    pos, quat = tcp_in_world(scene, hypotheses.pos, hypotheses.quat)
    free = [i for i in range(n) if open_gripper_collision(scene, pos[i], quat[i], preshape) is None]
    return scene, preshape, [(i, pos[i], quat[i]) for i in free]


@pytest.fixture(scope="module")
def mug():
    return _scene_and_poses("mug", "free_float")


@pytest.fixture(scope="module")
def mug_on_warp(mug):
    scene, preshape, poses = mug
    return dict(warp_trials.WarpTrials(scene, preshape, 8, "cpu").run(poses))


def test_warp_gives_the_cpu_outcome_in_most_trials(mug, mug_on_warp):
    scene, preshape, poses = mug
    cpu = {i: run_trial_world(scene, pos, quat, preshape) for i, pos, quat in poses}
    assert sorted(mug_on_warp) == sorted(cpu)  # every hypothesis once
    assert len(cpu) >= 20
    outcomes = Counter(r.outcome for r in cpu.values())
    assert outcomes["success"] >= 2 and outcomes["failure_missed"] >= 2  # both kinds are tried
    same = [i for i in cpu if cpu[i].outcome == mug_on_warp[i].outcome]
    assert len(same) >= 0.85 * len(cpu), (
        Counter(r.outcome for r in mug_on_warp.values()),
        outcomes,
    )
    for i in same:
        a, b = cpu[i], mug_on_warp[i]
        assert b.reason == a.reason or a.outcome != "failure_missed"
        assert b.finger_opening == pytest.approx(a.finger_opening, abs=1e-3)
        assert b.finger_opening_cmd == a.finger_opening_cmd
        if a.outcome == "failure_missed":  # closing on nothing, stopping within two checks
            assert abs(b.steps - a.steps) <= 20 and b.n_contacts == 0
        if a.outcome == "success":  # the same grip, measured the same way
            assert abs(b.steps - a.steps) <= 20  # the fingers stop within two checks
            assert sorted(set(b.contact_finger.tolist())) == [0, 1]
            # The net squeeze (the contacts themselves may split differently).
            assert squeeze(b.contact_normal, b.contact_force, b.contact_finger) == pytest.approx(
                squeeze(a.contact_normal, a.contact_force, a.contact_finger), rel=0.05
            )
            # Normals point from the finger into the object: opposed fingers, opposed normals.
            n0 = b.contact_normal[b.contact_finger == 0].mean(axis=0)
            n1 = b.contact_normal[b.contact_finger == 1].mean(axis=0)
            assert n0 @ n1 < -0.5
            assert b.disp_lift < scene.options.drop_tolerance
        assert b.wall_time > 0 and b.sim_time == pytest.approx(b.steps * scene.options.timestep)


def test_results_do_not_depend_on_the_number_of_worlds(mug, mug_on_warp):
    scene, preshape, poses = mug
    other = dict(warp_trials.WarpTrials(scene, preshape, 3, "cpu").run(poses[:12]))
    for i, result in other.items():
        expected = mug_on_warp[i]
        assert (result.outcome, result.reason, result.steps) == (
            expected.outcome, expected.reason, expected.steps
        )  # fmt: skip
        for name in ("contact_pos", "contact_force", "contact_finger"):
            np.testing.assert_array_equal(getattr(result, name), getattr(expected, name))
        for name in ("finger_opening", "disp_close", "disp_lift", "q1", "q2", "q3"):
            np.testing.assert_equal(getattr(result, name), getattr(expected, name))


def test_a_sphere_wider_than_the_jaw_never_succeeds_on_warp():
    scene, preshape, poses = _scene_and_poses("sphere:0.05", "free_float", n=300)
    assert len(poses) >= 5  # the claim is about simulated grasps
    results = dict(warp_trials.WarpTrials(scene, preshape, 8, "cpu").run(poses))
    assert "success" not in {r.outcome for r in results.values()}
    assert len(results) == len(poses)


def test_what_mujoco_warp_does_not_support_is_named_before_any_work():
    scene, preshape, _ = _scene_and_poses("box", "free_float", n=1)
    scene.model.opt.solver = mujoco.mjtSolver.mjSOL_PGS  # this scene only: built for the test
    with pytest.raises(
        SimulationError,
        match=r"MuJoCo Warp cannot simulate the scene of 'free_float' with gripper "
        r"'parallel_jaw': mjSOL_PGS is unsupported\. \(use the CPU backend, --backend local\)",
    ):
        warp_trials.WarpTrials(scene, preshape, 2, "cpu")


def test_running_out_of_contact_memory_stops_with_the_capacities(mug, monkeypatch):
    scene, preshape, poses = mug
    monkeypatch.setattr(warp_trials, "_capacity", lambda scene: (1, 4))
    engine = warp_trials.WarpTrials(scene, preshape, 2, "cpu")
    with pytest.raises(
        SimulationError, match=r"MuJoCo Warp overflow \(.*\) with nconmax=1, njmax=4"
    ):
        list(engine.run(poses))


def test_a_number_of_worlds_that_is_not_one_is_refused(mug):
    scene, preshape, _ = mug
    for bad in (0, 2.5, True):
        with pytest.raises(
            ConfigError, match=rf"nworld={bad!r}; expected a whole number of worlds >= 1"
        ):
            warp_trials.WarpTrials(scene, preshape, bad, "cpu")  # type: ignore[arg-type]


def test_the_default_number_of_worlds_on_the_cpu(mug):
    scene, _, _ = mug
    assert warp_trials.default_nworld(scene, "cpu") == warp_trials.CPU_NWORLD


def test_missing_mujoco_warp_says_how_to_install_it(monkeypatch):
    monkeypatch.setitem(sys.modules, "mujoco_warp", None)  # import mujoco_warp raises ImportError
    with pytest.raises(
        ConfigError, match=r"the warp backend needs MuJoCo Warp .*pip install 'grasplens\[gpu\]'"
    ):
        warp_trials.import_warp()

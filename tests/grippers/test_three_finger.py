"""The SDH-2-like three-finger hand: model, closing without an object, grasps, parameter errors."""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np
import pytest

from grasplens.errors import GripperError
from grasplens.geometry import SE3
from grasplens.grippers.three_finger import PRESHAPES, SDH2, pad_positions
from grasplens.objects import load_object
from grasplens.sim import build_scene, parse_context, run_batch, run_trial
from grasplens.sim.sampler import SurfaceSampler
from grasplens.sim.trial import open_gripper_collision, tcp_in_world

FROM_ABOVE = (0.0, 1.0, 0.0, 0.0)  # wxyz: TCP +z (the approach) along world -z


@pytest.fixture(scope="module")
def sphere():
    return load_object("sphere")


@pytest.fixture(scope="module")
def scene(sphere):
    return build_scene(sphere, SDH2, parse_context("free_float"))


def _reset_far(scene, preshape: str):
    m, d = scene.model, scene.data
    mujoco.mj_resetData(m, d)
    m.body_pos[scene.tcp_body] = [0.0, 0.0, 0.5]  # nowhere near the object
    m.body_quat[scene.tcp_body] = [1.0, 0.0, 0.0, 0.0]
    d.qpos[scene.joint_qpos] = SDH2.open_qpos(preshape)
    d.ctrl[scene.actuators] = SDH2.open_qpos(preshape)[1:]  # one servo drives both base hinges
    mujoco.mj_forward(m, d)


def test_model_has_seven_actuated_dof_and_steps(scene):
    m, d = scene.model, scene.data
    assert scene.n_fingers == 3
    assert len(scene.joint_qpos) == 8  # 6 finger hinges + 2 base hinges coupled into one DOF
    assert len(scene.actuators) == 7
    _reset_far(scene, "cpar")
    mujoco.mj_step(m, d, 50)
    assert np.all(np.isfinite(d.qpos))
    np.testing.assert_allclose(d.qpos[scene.joint_qpos], SDH2.open_qpos("cpar"), atol=2e-3)


def test_pad_kinematics_match_the_compiled_model(scene):
    m, d = scene.model, scene.data
    pads = [
        mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, f"finger{k}_distal_pad") for k in range(3)
    ]
    rot = d.xmat[scene.tcp_body].reshape(3, 3)
    for preshape in SDH2.preshapes:
        _reset_far(scene, preshape)
        faces = [
            rot.T
            @ (
                d.geom_xpos[g]
                + d.geom_xmat[g].reshape(3, 3)[:, 0] * m.geom_size[g, 0]
                - d.xpos[scene.tcp_body]
            )
            for g in pads
        ]
        np.testing.assert_allclose(faces, pad_positions(SDH2, d.qpos[scene.joint_qpos]), atol=1e-9)
    # The TCP is where the closed cball pads meet: on the centre line, level with the pads.
    closed = pad_positions(SDH2, SDH2.closed_qpos("cball"))
    np.testing.assert_allclose(closed[:, 2], 0.0, atol=1e-9)
    assert np.all(np.linalg.norm(closed[:, :2], axis=1) < 0.005)


@pytest.mark.parametrize("preshape", ["cpar", "cparsmall", "cball", "ccyl"])
def test_closing_on_nothing_reaches_the_target_with_symmetric_base(scene, preshape):
    _reset_far(scene, preshape)
    m, d = scene.model, scene.data
    d.ctrl[scene.actuators] = SDH2.close_ctrl(preshape)
    mujoco.mj_step(m, d, 200)  # 0.4 s; the fingers close in ~0.2-0.35 s
    q = d.qpos[scene.joint_qpos]
    np.testing.assert_allclose(q, SDH2.closed_qpos(preshape), atol=3e-3)
    np.testing.assert_allclose(q[0], q[1], atol=1e-3)  # one DOF: the base joints are coupled
    np.testing.assert_allclose(q[0], np.deg2rad(PRESHAPES[preshape].base_rotation), atol=1e-3)
    assert np.max(np.abs(d.qvel[scene.joint_dof])) < 0.05  # settled, no chatter


def test_opening_is_wide_open_and_near_zero_closed():
    assert SDH2.opening(SDH2.open_qpos("cpar")) > 0.12
    for preshape in ("cpar", "cparsmall", "cball"):
        assert SDH2.opening(SDH2.closed_qpos(preshape)) < 0.005


# The SDH-2 as RobWorkSim models it (the seed's simulator; SchunkHand.wc.xml and the collision
# hulls of test/testfiles/devices/SDH2): finger axes on a 38.105 mm radius, 86.5 mm between
# the finger's axes, 68.5 mm from the distal axis to the tip, links ~28 mm wide with their
# inner face 14.8 mm from the axis; and its preshapes (rwsimlibs/plugins/SimTaskPlugin.cpp,
# radians): SDH_BALL / SDH_CYL open at (-1.048, 0.174), SDH_PAR1 at (-0.296, 0.240).
ROBWORK_OPEN = {"cparsmall": (-0.296, 0.240), "cball": (-1.048, 0.174), "ccyl": (-1.048, 0.174)}


@pytest.mark.parametrize("preshape", sorted(ROBWORK_OPEN))
def test_open_preshapes_are_the_seed_simulators(preshape):
    q = SDH2.open_qpos(preshape)
    np.testing.assert_allclose(q[2:].reshape(3, 2), [ROBWORK_OPEN[preshape]] * 3, atol=1e-3)
    base = {"cball": np.deg2rad(60.0)}.get(preshape, 0.0)
    np.testing.assert_allclose(q[:2], base, atol=1e-3)  # SDH_BALL: 1.047 rad, others 0


def test_fingers_have_the_sdh2_dimensions(scene):
    m, d = scene.model, scene.data
    _reset_far(scene, "cball")  # base rotation 60°: the three fingers 120° apart
    rot = d.xmat[scene.tcp_body].reshape(3, 3)

    def in_tcp(body):
        return rot.T @ (d.xpos[body] - d.xpos[scene.tcp_body])

    bodies = [
        mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, f"finger{k}_proximal_link") for k in range(3)
    ]
    axes = np.array([in_tcp(b) for b in bodies])
    np.testing.assert_allclose(np.linalg.norm(axes[:, :2], axis=1), 0.038105, atol=1e-5)
    np.testing.assert_allclose(np.linalg.norm(axes[0] - axes[1]), 0.066, atol=1e-4)
    for k in range(3):
        distal = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, f"finger{k}_distal")
        proximal = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, f"finger{k}_proximal")
        pad = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, f"finger{k}_distal_pad")
        np.testing.assert_allclose(2 * m.geom_size[proximal, 2], 0.0865)  # axis to axis
        np.testing.assert_allclose(2 * m.geom_size[distal, 2], 0.0685)  # axis to tip
        np.testing.assert_allclose(2 * m.geom_size[distal, 1], 0.028)  # across the link
        inner = m.geom_pos[pad, 0] + m.geom_size[pad, 0]  # the pad's face, from the axis
        np.testing.assert_allclose(inner, 0.0148, atol=2e-4)


def test_open_pad_gaps_admit_the_tomato_can():
    # Thumb pad face to the midpoint of the other two (m): cparsmall opens to 83 mm, so the
    # 6.7 cm can fits between its pads (the old 53 mm did not); cball and ccyl open wide.
    gaps = {p: SDH2.opening(SDH2.open_qpos(p)) for p in SDH2.preshapes}
    np.testing.assert_allclose(gaps["cparsmall"], 0.0832, atol=5e-4)
    np.testing.assert_allclose(gaps["cpar"], 0.1389, atol=5e-4)
    assert gaps["cball"] > 0.2 and gaps["ccyl"] > 0.2


# Seed 001, Table 2, tomato in free float: success with collisions / success without, i.e. the
# share of hypotheses whose open hand does not overlap the object.
PAPER_FREE_SHARE = {
    "cpar": 24.9 / 48.5,
    "cparsmall": 5.5 / 30.4,
    "cball": 72.0 / 84.9,
    "ccyl": 59.9 / 72.3,
}


def test_non_colliding_share_on_a_tomato_can_is_near_the_papers():
    # A cylinder of the YCB tomato soup can's size (6.7 cm across, 10.1 cm tall); eq. 2 poses.
    can = load_object("cylinder:0.0335x0.101")
    scene = build_scene(can, SDH2, parse_context("free_float"))
    hypotheses = SurfaceSampler().sample(can.mesh, 0, np.arange(1500))
    pos, quat = tcp_in_world(scene, hypotheses.pos, hypotheses.quat)
    for preshape, paper in PAPER_FREE_SHARE.items():
        free = np.mean(
            [
                open_gripper_collision(scene, p, q, preshape) is None
                for p, q in zip(pos, quat, strict=True)
            ]
        )
        assert abs(free - paper) < 0.15, (preshape, free, paper)


@pytest.mark.parametrize("preshape", ["cpar", "cparsmall", "cball", "ccyl"])
def test_every_preshape_grasps_the_sphere(scene, sphere, preshape):
    table = run_batch(scene, sphere.mesh, sphere.name, preshape, 0, np.arange(60))
    outcomes = table.column("outcome").to_pylist()
    assert outcomes.count("success") > 0
    assert "sim_failure" not in outcomes


def test_pads_are_about_2_by_3_cm_with_rubber_friction(scene):
    m = scene.model
    pad = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "finger0_distal_pad")
    np.testing.assert_allclose(2 * m.geom_size[pad, 1:], [0.02, 0.03])
    assert m.geom_friction[pad, 0] >= 0.8 and m.geom_condim[pad] == 4


@pytest.mark.parametrize("preshape", ["cpar", "cball"])
def test_hand_placed_grasp_from_above_lifts_the_sphere(scene, preshape):
    for depth in (0.0, 0.02):  # TCP at the centre, and 2 cm past it
        result = run_trial(scene, SE3((0.0, 0.0, -depth), FROM_ABOVE), preshape)
        assert result.outcome == "success", result.reason
        assert set(result.contact_finger.tolist()) == {0, 1, 2}
        assert result.disp_lift < scene.options.drop_tolerance
        # Stopped on the 6 cm sphere, not at the closed target (cball's pads stop on a circle
        # of ~17 mm radius below the equator: opening 1.5 x 17 mm).
        assert result.finger_opening > 0.02 > result.finger_opening_cmd


def test_random_hypotheses_on_the_sphere_succeed_sometimes_and_never_fail_physics(scene, sphere):
    table = run_batch(scene, sphere.mesh, sphere.name, "cball", 0, np.arange(300))
    outcomes = table.column("outcome").to_pylist()
    assert "sim_failure" not in outcomes
    assert 0 < outcomes.count("success") < len(outcomes)


def test_a_sphere_wider_than_the_open_hand_never_succeeds():
    big = load_object("sphere:0.25")  # 50 cm across; the open hand spans ~15 cm
    scene = build_scene(big, SDH2, parse_context("free_float"))
    outcomes = []
    for preshape in SDH2.preshapes:
        table = run_batch(scene, big.mesh, big.name, preshape, 0, np.arange(400))
        outcomes += table.column("outcome").to_pylist()
    simulated = [o for o in outcomes if o not in ("collision", "object_collision")]
    assert len(simulated) > 0  # the claim is about simulated grasps, so there must be some
    assert "success" not in outcomes


def test_unknown_preshape_lists_the_known_ones():
    with pytest.raises(
        GripperError, match="no preshape 'c0'; expected one of cpar, cparsmall, cball, ccyl"
    ):
        SDH2.close_ctrl("c0")


@pytest.mark.parametrize(
    "field", ["proximal_length", "distal_torque", "close_speed", "finger_armature", "torque_band"]
)
@pytest.mark.parametrize("value", [0.0, -1.0, float("nan")])
def test_non_positive_parameters_are_refused(field, value):
    with pytest.raises(GripperError, match=f"{field}="):
        dataclasses.replace(SDH2, **{field: value})


def test_bad_sizes_and_friction_are_refused():
    with pytest.raises(GripperError, match="palm_size="):
        dataclasses.replace(SDH2, palm_size=(0.09, 0.0, 0.04))
    with pytest.raises(GripperError, match="pad_friction=-0.5"):
        dataclasses.replace(SDH2, pad_friction=-0.5)
    with pytest.raises(GripperError, match="longer than the distal link"):
        dataclasses.replace(SDH2, distal_length=0.02)

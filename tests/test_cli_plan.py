"""``grasplens plan`` on a cloud file, a depth image and a stereo pair of a simulated box."""

from __future__ import annotations

import json
import os

os.environ.setdefault("MUJOCO_GL", "egl")  # effective only if mujoco is not imported yet

import cv2  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

import grasplens.cli.plan  # noqa: E402, F401  (registers the command)
from grasplens.cli import main  # noqa: E402
from grasplens.figures import PNG_SIGNATURE  # noqa: E402
from grasplens.planning import simulated_cloud  # noqa: E402

BOX = "box:0.06x0.08x0.1"


needs_gl = pytest.mark.needs_gl


@pytest.fixture(scope="module")
def sim():
    return simulated_cloud(BOX, seed=4)


def _pose_text(pose) -> str:
    return ",".join(f"{v:.9f}" for v in (*pose.pos, *pose.quat))


@needs_gl
def test_plan_of_a_cloud_file_prints_json_and_writes_the_folder(sim, tmp_path, capsys):
    path = tmp_path / "box.npy"
    np.save(path, sim.points)
    vp = ",".join(str(v) for v in sim.viewpoint)
    out = tmp_path / "out"
    args = ["plan", str(path), "--task", "explore", f"--viewpoint={vp}", "--n-candidates", "3",
            "--n-orientations", "4", "--json", "--out", str(out)]  # fmt: skip
    assert main(args) == 0
    data = json.loads(capsys.readouterr().out)
    np.testing.assert_allclose(data["bbox"]["size"], (0.10, 0.08, 0.06), atol=0.01)
    assert data["chosen"]["normal"][2] > 0.98 and len(data["candidates"]) == 3
    assert json.loads((out / "plan.json").read_text()) == data
    assert (out / "plan_views.png").read_bytes()[:8] == PNG_SIGNATURE
    assert "Power grasp plan (explore)" in (out / "report.html").read_text()


@needs_gl
def test_plan_of_a_depth_image_with_the_camera_pose_prints_a_summary(sim, tmp_path, capsys):
    from grasplens.perception.depth import write_depth_png

    write_depth_png(tmp_path / "depth.png", sim.depth)
    k = sim.intrinsics
    (tmp_path / "K.json").write_text(json.dumps({"fx": k.fx, "fy": k.fy, "cx": k.cx, "cy": k.cy}))
    args = ["plan", "--depth", str(tmp_path / "depth.png"), "--intrinsics",
            str(tmp_path / "K.json"), f"--camera-pose={_pose_text(sim.pose_world_cam)}",
            "--n-candidates", "3", "--n-orientations", "4"]  # fmt: skip
    assert main(args) == 0
    out = capsys.readouterr().out
    assert out.startswith("object: 0.10") and "chosen: candidate" in out and "joints" in out


@needs_gl
def test_plan_of_a_stereo_pair(tmp_path, capsys):
    from grasplens.objects import load_object
    from grasplens.sim import parse_context
    from grasplens.sim.camera import CameraIntrinsics, camera_scene, look_at, render_stereo

    scene = camera_scene(load_object(BOX), parse_context("table:0"))
    pose = look_at((-0.3, -0.05, 0.35), (0.0, 0.0, 0.03))
    k = CameraIntrinsics.from_fovy(320, 240, 45.0)
    pair = render_stereo(scene.model, scene.data, k, pose, 0.06)
    for name, image in (("left.png", pair.left), ("right.png", pair.right)):
        cv2.imwrite(str(tmp_path / name), cv2.cvtColor(image, cv2.COLOR_RGB2BGR))
    calib = {"fx": k.fx, "cx": k.cx, "cy": k.cy, "baseline": 0.06}
    (tmp_path / "calib.json").write_text(json.dumps(calib))
    args = ["plan", "--stereo", str(tmp_path / "left.png"), str(tmp_path / "right.png"),
            "--calib", str(tmp_path / "calib.json"), f"--camera-pose={_pose_text(pose)}",
            "--task", "explore", "--n-candidates", "3", "--n-orientations", "4",
            "--json"]  # fmt: skip
    assert main(args) == 0
    data = json.loads(capsys.readouterr().out)
    np.testing.assert_allclose(data["bbox"]["size"], (0.10, 0.08, 0.06), atol=0.015)
    assert data["chosen"] is not None and data["chosen"]["normal"][2] > 0.95


def test_help_has_examples(capsys):
    assert main(["plan", "--help"]) == 0
    text = capsys.readouterr().out
    assert "Examples:" in text and "--stereo" in text and "--camera-pose" in text


@pytest.mark.parametrize(
    ("args", "message"),
    [
        ([], "give one input: a CLOUD file, --depth"),
        (["c.npy", "--depth", "d.png"], "got CLOUD, --depth"),
        (["--depth", "d.png", "--intrinsics", "k.json"], "pass --camera-pose x,y,z,qw,qx,qy,qz"),
        (["--depth", "d.png", "--camera-pose", "0,0,0,1,0,0,0"], "--depth needs --intrinsics"),
        (
            ["--stereo", "l.png", "r.png", "--camera-pose", "0,0,0,1,0,0,0"],
            "--stereo needs --calib",
        ),
        (["c.npy", "--camera-pose", "0,0,1"], "'0,0,1' is not 7 finite numbers"),
        (["c.npy", "--camera-pose", "0,0,1,0,0,0,0"], "has a zero quaternion"),
        (["c.npy", "--viewpoint", "a,b,c"], "'a,b,c' is not 3 finite numbers"),
        (["c.npy", "--n-orientations", "73"], "73 is not in the range 1<=x<=72"),
        (["c.npy", "--n-candidates", "101"], "101 is not in the range 1<=x<=100"),
        (["c.npy", "--n", "0"], "0 is not in the range 1<=x<=100"),
    ],
)
def test_usage_errors_are_one_line(args, message, capsys):
    assert main(["plan", *args]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1


def test_a_missing_cloud_and_a_bad_model_are_one_line_errors(tmp_path, capsys):
    assert main(["plan", str(tmp_path / "none.ply")]) == 1
    err = capsys.readouterr().err
    assert err.startswith("error: ") and "none.ply" in err and err.count("\n") == 1
    path = tmp_path / "c.npy"
    np.save(path, np.random.default_rng(0).uniform(size=(50, 3)))
    (tmp_path / "m.json").write_text("{not json")
    assert main(["plan", str(path), "--lssvm", str(tmp_path / "m.json")]) == 1
    assert "is not valid JSON" in capsys.readouterr().err
    assert main(["plan", str(path), "--lssvm", str(tmp_path / "missing.json")]) == 1
    assert "does not exist; expected the lssvm.json (or session.json)" in capsys.readouterr().err


def test_plan_of_a_simulated_view_uses_the_learned_model_of_a_session(tmp_path, capsys):
    """--simulate renders the cloud; --lssvm takes plan-session's lssvm.json or session.json,
    and the learned v(p) enters the candidates' scores."""
    from grasplens.learn.lssvm import LSSVMRegressor

    model = LSSVMRegressor(gamma=1.0, sigma=0.01).fit([[0.0], [0.01], [0.05]], [0.0, 1.0, 0.0])
    (tmp_path / "lssvm.json").write_text(json.dumps(model.to_dict()))
    (tmp_path / "session.json").write_text(json.dumps({"model": model.to_dict(), "grasps": []}))
    runs = {}
    for name in ("none", "lssvm.json", "session.json"):
        extra = [] if name == "none" else ["--lssvm", str(tmp_path / name)]
        argv = ["plan", "--simulate", "cylinder:0.03x0.12", "--task", "explore", "--json"]
        assert main([*argv, *extra]) == 0
        runs[name] = json.loads(capsys.readouterr().out)
    plan = runs["lssvm.json"]
    assert plan["source"].startswith("a simulated depth camera's view of cylinder:0.03x0.12")
    assert plan["bbox"]["size"][2] == pytest.approx(0.12, abs=0.01)
    learned = [c["learned_term"] for c in plan["candidates"]]
    expected = np.clip(model.predict([[c["curvature"]] for c in plan["candidates"]]), 0, 1)
    np.testing.assert_allclose(learned, expected, atol=1e-9)
    assert runs["session.json"]["candidates"] == plan["candidates"]
    assert all(c["learned_term"] == 0.5 for c in runs["none"]["candidates"])  # the prior


def test_an_object_of_too_few_points_is_a_one_line_error_naming_the_count(tmp_path, capsys):
    rng = np.random.default_rng(0)
    table = np.column_stack([rng.uniform(-0.2, 0.2, (2000, 2)), np.zeros(2000)])
    speck = np.array([0.0, 0.0, 0.05]) + rng.uniform(-0.005, 0.005, (6, 3))
    path = tmp_path / "speck.npy"
    np.save(path, np.vstack([table, speck]))
    assert main(["plan", str(path), "--no-progress"]) == 1
    err = capsys.readouterr().err
    assert err.startswith("error: the object has 6 points, fewer than the k = 16 neighbours")
    assert "plan_grasp(k=...)" in err and err.count("\n") == 1


@needs_gl
def test_the_old_spellings_n_and_m_still_work_with_a_note(sim, tmp_path, capsys):
    path = tmp_path / "c.npy"
    np.save(path, sim.points)
    vp = ",".join(str(v) for v in sim.viewpoint)
    new = ["plan", str(path), f"--viewpoint={vp}", "--json", "--no-progress"]
    assert main([*new, "--n-candidates", "2", "--n-orientations", "3"]) == 0
    expected = json.loads(capsys.readouterr().out)
    assert main([*new, "--n", "2", "--m", "3"]) == 0
    captured = capsys.readouterr()
    assert captured.err == "note: --n is now --n-candidates\nnote: --m is now --n-orientations\n"
    assert json.loads(captured.out)["chosen"] == expected["chosen"]
    assert main([*new, "--m", "3", "--n-orientations", "4"]) == 2
    assert "--m and --n-orientations are one option" in capsys.readouterr().err


def test_an_object_too_big_for_the_hand_says_not_planned_once(tmp_path, capsys):
    rng = np.random.default_rng(1)
    table = np.column_stack([rng.uniform(-0.4, 0.4, (4000, 2)), np.zeros(4000)])
    top = np.column_stack([rng.uniform(-0.15, 0.15, (3000, 2)), np.full(3000, 0.1)])
    path = tmp_path / "big.npy"
    np.save(path, np.vstack([table, top]))
    assert main(["plan", str(path), "--no-progress"]) == 0
    out = capsys.readouterr().out
    assert out.count("not planned") == 1 and "not planned: too big for the hand" in out

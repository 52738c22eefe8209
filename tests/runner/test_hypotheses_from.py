"""Runs on given poses (``hypotheses_from``): a file of a sampled run's poses reproduces its trials,
CSV and NPY files of the same poses give the same rows, the file's ids are the hypothesis ids,
run.json records the file's sha256 so a resume with an edited file is refused naming it, and the
analyses (transfer, report) work on such runs."""

from __future__ import annotations

import hashlib
import json

import h5py
import numpy as np
import pandas as pd
import pytest
from numpy.testing import assert_allclose

from grasplens.analysis import transfer_tables
from grasplens.cli import main
from grasplens.database import read
from grasplens.database.acronym import read_acronym
from grasplens.database.acronym_export import export_acronym
from grasplens.errors import ConfigError
from grasplens.geometry.se3 import SE3, quat_to_matrix
from grasplens.report.simulation import write_simulation_report
from grasplens.runner import Neighbourhood, RunConfig, simulate
from grasplens.runner.config import load_run_config
from grasplens.sim.given import read_given_poses

CONTEXTS = ("free_float", "table:0")
POSE = ["pos_x", "pos_y", "pos_z", "quat_w", "quat_x", "quat_y", "quat_z"]
# The columns that depend on how the pose was chosen (sampled surface point and offset) or on
# the machine, not on the trial.
CHOICE = ["surface_x", "surface_y", "surface_z", "offset_d", "wall_time"]


def _rows(out) -> pd.DataFrame:
    trials = read(out).drop(columns=["wall_time"])
    return trials.sort_values(["context", "hypothesis_id"]).reset_index(drop=True)


@pytest.fixture(scope="module")
def sampled(tmp_path_factory):
    """A sampled run of the cylinder, and the poses of the hypotheses that do not overlap it in
    either context (successes, misses, drops and table collisions), as a frame with ids."""
    out = tmp_path_factory.mktemp("sampled") / "db"
    simulate(RunConfig(objects=("cylinder",), contexts=CONTEXTS, hypotheses=1500), out, workers=1)
    trials = read(out)
    outcome = trials.pivot(index="hypothesis_id", columns="context", values="outcome")
    clear = outcome[(outcome != "object_collision").all(axis=1)]
    held = clear.index[(clear == "success").any(axis=1)]
    keep = held.union(clear.index.difference(held)[: 30 - len(held)])
    poses = trials[(trials["context"] == "free_float") & trials["hypothesis_id"].isin(keep)]
    poses = poses.sort_values("hypothesis_id")
    assert (outcome.loc[keep] == "success").all(axis=1).sum() >= 3  # transfer is defined
    return out, poses


def _write_csv(path, ids, pose: np.ndarray):
    frame = pd.DataFrame(pose, columns=["x", "y", "z", "qw", "qx", "qy", "qz"])
    if ids is not None:
        frame.insert(0, "id", np.asarray(ids))
    frame.to_csv(path, index=False)
    return path


@pytest.fixture(scope="module")
def given(sampled, tmp_path_factory):
    """A run on the sampled poses, given as a CSV with the sampled run's ids."""
    _, poses = sampled
    root = tmp_path_factory.mktemp("given")
    path = _write_csv(root / "grasps.csv", poses["hypothesis_id"], poses[POSE].to_numpy())
    config = RunConfig(objects=("cylinder",), contexts=CONTEXTS, hypotheses_from=str(path))
    out = root / "db"
    simulate(config, out, workers=2)
    return config, out, path


def test_given_poses_reproduce_the_sampled_trials_with_their_ids(sampled, given):
    sampled_out, poses = sampled
    config, out, _ = given
    assert config.hypotheses == len(poses) and config.sampler == "given"
    rows = _rows(out)
    expected = _rows(sampled_out)
    expected = expected[expected["hypothesis_id"].isin(poses["hypothesis_id"])]
    expected = expected.reset_index(drop=True)
    assert rows["hypothesis_id"].tolist() == expected["hypothesis_id"].tolist()
    keep = [c for c in rows.columns if c not in CHOICE]
    pd.testing.assert_frame_equal(rows[keep], expected[keep])


def test_a_csv_and_an_npy_of_the_same_poses_give_the_same_rows(sampled, tmp_path):
    _, poses = sampled
    pose = poses[POSE].to_numpy()
    transforms = np.tile(np.eye(4), (len(pose), 1, 1))
    transforms[:, :3, :3] = quat_to_matrix(pose[:, 3:])
    transforms[:, :3, 3] = pose[:, :3]
    np.save(tmp_path / "grasps.npy", transforms)
    # The CSV holds the poses the NPY's matrices stand for, number for number.
    from_matrix = [SE3.from_matrix(t) for t in transforms]
    csv = _write_csv(
        tmp_path / "grasps.csv", None, np.array([(*p.pos, *p.quat) for p in from_matrix])
    )
    for name, path in (("npy", tmp_path / "grasps.npy"), ("csv", csv)):
        config = RunConfig(objects=("cylinder",), contexts=CONTEXTS, hypotheses_from=str(path))
        simulate(config, tmp_path / name, workers=1)
    a, b = _rows(tmp_path / "npy"), _rows(tmp_path / "csv")
    assert sorted(a["hypothesis_id"].unique()) == list(range(len(pose)))
    pd.testing.assert_frame_equal(a, b)
    assert_allclose(a[a["context"] == "free_float"][POSE].to_numpy()[:, :3], pose[:, :3], atol=0)


def test_run_json_records_the_file_and_its_sha256(given):
    config, out, path = given
    stored = json.loads((out / "run.json").read_text())
    entry = [i for i in stored["plan"]["inputs"] if i["role"] == "hypotheses file"]
    assert entry == [
        {
            "role": "hypotheses file",
            "name": "grasps.csv",
            "path": str(path.resolve()),
            "sha256": hashlib.sha256(path.read_bytes()).hexdigest(),
            "poses": config.hypotheses,
        }
    ]
    assert stored["plan"]["hypothesis_ids"] == sorted(pd.read_csv(path)["id"])
    assert stored["config"]["hypotheses_from"] == str(path.resolve())
    assert stored["config"]["sampler"] == "given"
    assert "tcp_offset" not in stored["config"]


def test_a_resume_with_an_edited_file_is_refused_naming_it(given):
    config, out, path = given
    assert simulate(config, out, workers=1).done == 0  # the same file: nothing to do
    original = path.read_text()
    try:
        frame = pd.read_csv(path)
        frame.loc[0, "x"] += 0.001
        frame.to_csv(path, index=False)
        edited = RunConfig(objects=("cylinder",), contexts=CONTEXTS, hypotheses_from=str(path))
        with pytest.raises(ConfigError) as info:
            simulate(edited, out, workers=1)
    finally:
        path.write_text(original)
    message = str(info.value)
    assert f"hypotheses file {str(path.resolve())!r} changed since the run" in message
    assert "Restore the file, or choose a new --out folder" in message


def test_the_stored_configuration_loads_without_reading_the_file_until_needed(given, tmp_path):
    config, out, path = given
    moved = tmp_path / "elsewhere.csv"
    original = path.read_bytes()
    path.rename(moved)
    try:
        stored = load_run_config(out)  # analyses read the configuration, not the poses
        assert stored.hypotheses == config.hypotheses
        assert stored.hypotheses_from == str(path.resolve())
        with pytest.raises(ConfigError, match=r"cannot read hypotheses file '.*grasps\.csv'"):
            stored.given_poses()
    finally:
        path.write_bytes(original)
    assert load_run_config(out).given_poses().sha256 == hashlib.sha256(original).hexdigest()


def test_a_stored_configuration_whose_file_lost_rows_is_refused(given, tmp_path):
    config, _, path = given
    short = tmp_path / "grasps.csv"
    pd.read_csv(path).iloc[:3].to_csv(short, index=False)
    d = dict(config.to_dict(), hypotheses_from=str(short))
    stored = RunConfig.from_dict(d)
    with pytest.raises(ConfigError, match=r"grasps\.csv' now holds 3 poses but the run has \d+"):
        stored.given_poses()


def test_transfer_and_the_report_work_on_a_run_of_given_poses(given, tmp_path):
    _, out, _ = given
    tables = transfer_tables(read(out), "free_float")
    mcc = tables["mcc"]
    assert [t for _, t in mcc.index] == ["table:0"]
    assert np.isfinite(mcc.to_numpy(dtype=float)).all()
    html = write_simulation_report(out, tmp_path / "report.html").read_text()
    assert "No transfer analysis" not in html


def test_a_tcp_offset_moves_each_gripper_pose_to_the_tcp(sampled, given, tmp_path):
    """Poses of a hand frame 10 cm behind the TCP, with that offset, give the TCP run's rows."""
    _, poses = sampled
    _, out, _ = given
    offset = SE3((0.0, 0.0, 0.1), (np.cos(0.3), 0.0, 0.0, np.sin(0.3)))
    hand = [SE3(tuple(p[:3]), tuple(p[3:])) @ offset.inverse() for p in poses[POSE].to_numpy()]
    path = _write_csv(
        tmp_path / "hand.csv", poses["hypothesis_id"], np.array([(*h.pos, *h.quat) for h in hand])
    )
    config = RunConfig(
        objects=("cylinder",),
        contexts=CONTEXTS,
        hypotheses_from=str(path),
        tcp_offset=(*offset.pos, *offset.quat),
    )
    simulate(config, tmp_path / "db", workers=1)
    rows, expected = _rows(tmp_path / "db"), _rows(out)
    assert_allclose(rows[POSE].to_numpy(), expected[POSE].to_numpy(), atol=1e-12)
    assert json.loads((tmp_path / "db" / "run.json").read_text())["config"]["tcp_offset"] == [
        *offset.pos,
        *offset.quat,
    ]


def test_a_neighbourhood_of_given_poses_perturbs_the_file_poses(given, tmp_path):
    config, _, path = given
    parents = tuple(int(i) for i in pd.read_csv(path)["id"][:2])
    nb = config.with_neighbourhood(Neighbourhood(parents, k=3))
    assert nb.hypotheses == 6
    simulate(nb, tmp_path / "nb", workers=1)
    assert sorted(read(tmp_path / "nb")["parent_id"].unique()) == sorted(parents)
    with pytest.raises(ConfigError, match=r"hypothesis id 1000000 is not in '.*grasps\.csv'"):
        config.with_neighbourhood(Neighbourhood((1_000_000,), k=3))


# ------------------------------------------------------------------------ configuration errors
def test_a_tcp_offset_without_a_file_is_refused():
    with pytest.raises(ConfigError, match="tcp_offset is given without hypotheses_from"):
        RunConfig(objects=("box",), tcp_offset=(0.0, 0.0, 0.1))


def test_the_given_sampler_without_a_file_is_refused():
    with pytest.raises(ConfigError, match="sampler 'given' needs hypotheses_from"):
        RunConfig(objects=("box",), sampler="given")


def test_another_sampler_with_a_file_is_refused(given):
    _, _, path = given
    with pytest.raises(ConfigError, match="sampler 'top_down' and hypotheses_from .* both"):
        RunConfig(objects=("box",), sampler="top_down", hypotheses_from=str(path))


@pytest.mark.parametrize(
    ("key", "value", "expected"),
    [("hypotheses_from", 3, "expected str"), ("tcp_offset", "0,0,1", "expected list")],
)
def test_a_stored_configuration_with_a_wrong_type_is_refused(given, key, value, expected):
    config, _, _ = given
    d = dict(config.to_dict(), **{key: value})
    with pytest.raises(ConfigError, match=f"run configuration key '{key}' is .*; {expected}"):
        RunConfig.from_dict(d)


# ------------------------------------------------------------------------------------------ CLI
def _simulate(capsys, *args: str) -> tuple[int, str]:
    capsys.readouterr()
    code = main(["simulate", "cylinder", "--workers", "1", "--no-progress", *args])
    return code, capsys.readouterr().err


def test_the_cli_simulates_an_acronym_file_with_its_tcp_offset(sampled, tmp_path, capsys):
    _, poses = sampled
    pose = poses[POSE].to_numpy()[:5]
    offset = SE3((0.0, 0.0, 0.1034))
    hand = [(SE3(tuple(p[:3]), tuple(p[3:])) @ offset.inverse()).as_matrix() for p in pose]
    with h5py.File(tmp_path / "grasps.h5", "w") as f:  # ACRONYM's layout
        f["grasps/transforms"] = np.array(hand)
        f["grasps/qualities/flex/object_in_gripper"] = np.ones(len(hand))
        f["object/file"] = "meshes/Cylinder/abc.obj"
        f["object/scale"] = 1.0
    code, err = _simulate(capsys, "--hypotheses-from", str(tmp_path / "grasps.h5"),
                          "--tcp-offset", "0,0,0.1034", "--out", str(tmp_path / "db"))  # fmt: skip
    assert code == 0, err
    rows = read(tmp_path / "db")
    assert sorted(rows["hypothesis_id"]) == list(range(5))
    assert_allclose(rows.sort_values("hypothesis_id")[POSE].to_numpy(), pose, atol=1e-12)
    # Exported back, the file holds the simulated TCP poses (ACRONYM's hand poses @ the offset)
    # and grasplens' ids; read again, it gives the same poses.
    (exported,) = export_acronym(tmp_path / "db", "free_float", tmp_path / "export")
    back = read_acronym(exported)
    tcp = np.array(hand) @ offset.as_matrix()
    assert_allclose(back.transforms, tcp, atol=1e-9)
    again = read_given_poses(exported)
    assert_allclose(again.pos, pose[:, :3], atol=1e-9)
    assert sorted(again.ids) == list(range(5))


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--hypotheses", "5"], "--hypotheses and --hypotheses-from both choose the hypotheses"),
        (["--sampler", "top_down"], "--sampler and --hypotheses-from both choose"),
    ],
)
def test_the_cli_refuses_a_second_choice_of_hypotheses(given, tmp_path, capsys, args, message):
    _, _, path = given
    code, err = _simulate(capsys, "--hypotheses-from", str(path), *args, "--out", str(tmp_path))
    assert code != 0 and message in err


def test_the_cli_refuses_a_tcp_offset_without_a_file(tmp_path, capsys):
    code, err = _simulate(capsys, "--tcp-offset", "0,0,0.1", "--out", str(tmp_path / "db"))
    assert code != 0 and "--tcp-offset applies to --hypotheses-from FILE" in err


def test_the_cli_refuses_a_tcp_offset_that_is_not_3_or_7_numbers(given, tmp_path, capsys):
    _, _, path = given
    code, err = _simulate(capsys, "--hypotheses-from", str(path), "--tcp-offset", "0,0",
                          "--out", str(tmp_path / "db"))  # fmt: skip
    assert code != 0 and "'0,0'; expected X,Y,Z or X,Y,Z,QW,QX,QY,QZ" in err

"""``grasplens export``: a simulated database as ACRONYM files that read back to the stored poses
and outcomes; a wrong database, context or option is one error line."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal

from grasplens import database
from grasplens.cli import main
from grasplens.database.acronym import read_acronym
from grasplens.geometry.se3 import matrix_to_quat, quat_canonical
from tests.cli_run import run

SIMULATE = ["simulate", "sphere:0.02", "--context", "free_float", "--context", "table:0",
            "--hypotheses", "16", "--seed", "0", "--workers", "1", "--no-progress"]  # fmt: skip


@pytest.fixture(scope="module")
def simulated(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("export") / "sphere-db"
    assert main([*SIMULATE, "--out", str(out)]) == 0
    return out


def test_export_writes_acronym_files_that_round_trip(capsys, simulated, tmp_path):
    argv = ["export", str(simulated), "--format", "acronym", "--context", "free_float",
            "--out", str(tmp_path / "acronym"), "--json"]  # fmt: skip
    code, out, err = run(capsys, argv)
    assert code == 0, err
    (path,) = map(Path, json.loads(out))
    assert path.parent == tmp_path / "acronym"
    stored = database.read(simulated, filters=[("context", "=", "free_float")])
    grasps = read_acronym(path)
    assert len(grasps) == len(stored) == 16
    assert_allclose(grasps.transforms[:, :3, 3], stored[["pos_x", "pos_y", "pos_z"]], atol=1e-9)
    quat = quat_canonical(np.stack([matrix_to_quat(t[:3, :3]) for t in grasps.transforms]))
    expected = quat_canonical(stored[["quat_w", "quat_x", "quat_y", "quat_z"]].to_numpy())
    assert_allclose(quat, expected, atol=1e-9)
    assert_array_equal(grasps.success, stored["outcome"] == "success")
    assert grasps.success.any()  # the labels are not all one value
    assert grasps.grasplens is not None
    assert_array_equal(grasps.grasplens.outcome, stored["outcome"])
    assert_array_equal(grasps.grasplens.hypothesis_id, stored["hypothesis_id"])
    config = database.read_run_config(simulated)
    plan = database.read_run_plan(simulated)
    assert plan is not None
    assert grasps.mass == pytest.approx(plan["inputs"][0]["mass_kg"])
    assert grasps.friction == pytest.approx(config["friction"])
    assert grasps.scale == 1.0
    assert grasps.gripper == config["gripper"]


def test_export_can_exclude_collisions_and_prints_paths(capsys, simulated, tmp_path):
    argv = ["export", str(simulated), "--context", "table:0", "--out", str(tmp_path),
            "--collisions", "exclude"]  # fmt: skip
    code, out, err = run(capsys, argv)
    assert code == 0, err
    (line,) = out.strip().splitlines()
    assert line.endswith("sphere_table-0.h5")
    assert read_acronym(line).object_file == "sphere:0.02"  # a built-in: its spec
    extra = read_acronym(line).grasplens
    assert extra is not None
    assert not {"collision", "object_collision"} & set(extra.outcome)


def _error(capsys, argv: list[str]) -> str:
    code, _, err = run(capsys, argv)
    assert code != 0
    assert "Traceback" not in err
    (line,) = err.strip().splitlines()
    assert line.startswith("error: ")
    return line


def test_errors_are_one_line(capsys, simulated, tmp_path):
    out = str(tmp_path / "x")
    line = _error(capsys, ["export", str(simulated), "--context", "bin:0", "--out", out])
    assert "no trials of context 'bin:0'; its contexts: free_float, table:0" in line
    line = _error(
        capsys, ["export", str(tmp_path / "none"), "--context", "free_float", "--out", out]
    )
    assert "no grasp database" in line
    assert "--context" in _error(capsys, ["export", str(simulated), "--out", out])
    line = _error(
        capsys, ["export", str(simulated), "--format", "npz", "--context", "x", "--out", out]
    )
    assert "'npz' is not 'acronym'" in line


CUBE_OBJ = "".join(f"v {x} {y} {z}\n" for z in (0, 0.04) for x, y in
                   ((0, 0), (0.04, 0), (0.04, 0.04), (0, 0.04))) + "".join(
    f"f {a} {b} {c}\n" for a, b, c in ((1, 3, 2), (1, 4, 3), (5, 6, 7), (5, 7, 8), (1, 2, 6),
                                        (1, 6, 5), (2, 3, 7), (2, 7, 6), (3, 4, 8), (3, 8, 7),
                                        (4, 1, 5), (4, 5, 8)))  # fmt: skip


def test_objects_whose_names_differ_in_punctuation_get_one_file_each(capsys, tmp_path):
    # "a b", "a-b" and "a:b" all became a-b_free_float.h5 before: two objects' grasps lost.
    sizes = {"a b": 1.0, "a-b": 0.75, "a:b": 0.5}  # each cube its own size: its own poses
    paths = []
    for name, scale in sizes.items():
        path = tmp_path / "meshes" / f"{name}.obj"
        path.parent.mkdir(exist_ok=True)
        path.write_text(CUBE_OBJ.replace("0.04", f"{0.04 * scale:g}"))
        paths.append(str(path))
    db = tmp_path / "db"
    argv = ["simulate", *paths, "--context", "free_float", "--hypotheses", "6", "--mass",
            "0.1", "--decomposition", "hull", "--workers", "1", "--no-progress",
            "--out", str(db)]  # fmt: skip
    assert run(capsys, argv)[0] == 0
    code, out, err = run(capsys, ["export", str(db), "--context", "free_float", "--out",
                                  str(tmp_path / "acronym"), "--json"])  # fmt: skip
    assert code == 0, err
    written = sorted(Path(p).name for p in json.loads(out))
    assert written == ["a%20b_free_float.h5", "a%3Ab_free_float.h5", "a-b_free_float.h5"]
    assert sorted(p.name for p in (tmp_path / "acronym").iterdir()) == written
    stored = database.read(db)
    for name in sizes:
        grasps = read_acronym(tmp_path / "acronym" / database_name(name))
        rows = stored[stored["object"] == name]
        assert len(grasps) == len(rows) == 6
        assert grasps.object_file.endswith(f"{name}.obj")
        assert_allclose(grasps.transforms[:, :3, 3], rows[["pos_x", "pos_y", "pos_z"]], atol=1e-9)


def database_name(name: str) -> str:
    from grasplens.database.acronym_export import export_file_name

    return export_file_name(name, "free_float")


def test_help_has_examples(capsys):
    code, out, _ = run(capsys, ["export", "--help"])
    assert code == 0
    assert "Examples:" in out and "grasplens export mug-db --format acronym" in out

"""A run resolved once: canonical names, distinct objects, every input file hashed, flat memory."""

from __future__ import annotations

import json
import re
import tracemalloc
import warnings
from itertools import islice
from pathlib import Path

import numpy as np
import pytest
import trimesh

from grasplens.database import read
from grasplens.errors import (
    ConfigError,
    GraspLensError,
    GraspLensWarning,
    MassGuessWarning,
    SimulationError,
)
from grasplens.runner import RunConfig, plan_batches, simulate
from grasplens.runner import config as config_module
from grasplens.runner.local import default_workers
from grasplens.runner.plan import file_sha256


def _box_stl(path: Path, extents=(0.04, 0.04, 0.04)) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    trimesh.creation.box(extents=extents).export(path)
    return path


def test_resolve_loads_the_objects_and_builds_the_gripper_once(monkeypatch):
    config = RunConfig(objects=("box", "mug"), contexts=("table:0", "free_float"))
    calls = []
    real = config_module.get_gripper
    monkeypatch.setattr(
        config_module, "get_gripper", lambda *a, **k: calls.append(a) or real(*a, **k)
    )
    plan = config.resolve()
    assert len(calls) == 1
    assert plan.object_names == ("box", "mug")
    assert [c.name for c in plan.contexts] == ["table:0", "free_float"]
    assert plan.preshapes == ("c0",)
    assert plan.planned_trials() == 2 * 2 * 1 * config.hypotheses
    assert plan.identity()["hypothesis_ids"] is None


def test_a_whole_run_builds_its_gripper_once(tmp_path, monkeypatch):
    config = RunConfig(objects=("box",), contexts=("free_float",), hypotheses=20)
    calls = []
    real = config_module.get_gripper
    monkeypatch.setattr(
        config_module, "get_gripper", lambda *a, **k: calls.append(a) or real(*a, **k)
    )
    simulate(config, tmp_path / "db", workers=1)
    assert len(calls) == 1


def test_a_context_given_under_another_spelling_resumes_without_duplicating(tmp_path):
    out = tmp_path / "db"
    first = simulate(
        RunConfig(objects=("box",), contexts=("table:00",), hypotheses=30), out, workers=1
    )
    assert first.done == 30
    for spelling in ("table:0", " table:0 ", "table:000"):
        again = simulate(
            RunConfig(objects=("box",), contexts=(spelling,), hypotheses=30), out, workers=1
        )
        assert (again.done, again.skipped) == (0, 30)
    trials = read(out)
    assert len(trials) == 30 and set(trials["context"]) == {"table:0"}
    assert json.loads((out / "run.json").read_text())["config"]["contexts"] == ["table:0"]


@pytest.mark.parametrize(
    ("specs", "expected"),
    [
        (
            ("box:0.05x0.05x0.05", "box:0.03x0.08x0.1"),
            "objects 'box:0.05x0.05x0.05' and 'box:0.03x0.08x0.1' would both be stored as 'box'",
        ),
        (("sphere", "sphere:0.02"), "objects 'sphere' and 'sphere:0.02' would both be stored as"),
    ],
)
def test_two_objects_that_would_share_a_name_are_refused_before_anything_is_written(
    tmp_path, specs, expected
):
    with pytest.raises(ConfigError, match=re.escape(expected)):
        simulate(RunConfig(objects=specs, hypotheses=5), tmp_path / "db", workers=1)
    assert not (tmp_path / "db").exists()


def test_two_mesh_files_with_the_same_stem_are_refused(tmp_path):
    a = _box_stl(tmp_path / "a" / "part.stl")
    b = _box_stl(tmp_path / "b" / "part.stl", extents=(0.03, 0.05, 0.07))
    config = RunConfig(objects=(str(a), str(b)), hypotheses=5, decomposition="hull")
    with pytest.raises(ConfigError, match="would both be stored as 'part'.*distinct names"):
        config.resolve()


def test_every_mesh_file_is_hashed_and_an_edited_mesh_does_not_resume(tmp_path):
    mesh = _box_stl(tmp_path / "part.stl")
    out = tmp_path / "db"
    config = RunConfig(objects=(str(mesh),), hypotheses=20, decomposition="hull")
    simulate(config, out, workers=1)
    inputs = json.loads((out / "run.json").read_text())["plan"]["inputs"]
    assert inputs[0]["path"] == str(mesh) and inputs[0]["sha256"] == file_sha256(mesh)
    before = read(out)

    _box_stl(mesh, extents=(0.04, 0.04, 0.05))  # the same name, another geometry
    with pytest.raises(ConfigError, match=re.escape(f"object mesh {str(mesh)!r} changed since")):
        simulate(config, out, workers=1)
    assert len(read(out)) == len(before)  # nothing was mixed in


def test_workers_above_the_cores_are_capped_with_one_warning(tmp_path):
    config = RunConfig(objects=("box",), hypotheses=10)
    cores = default_workers()
    with pytest.warns(GraspLensWarning, match=f"{cores + 5} workers asked for.*using {cores}"):
        simulate(config, tmp_path / "db", workers=cores + 5)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        simulate(config, tmp_path / "db", workers=cores)


def test_planning_is_streamed_so_memory_does_not_grow_with_the_hypotheses():
    plan = RunConfig(objects=("box",), contexts=("free_float",), hypotheses=10**8).resolve()
    tracemalloc.start()
    try:
        total, tasks = plan_batches(plan, {}, workers=2)
        first = list(islice(tasks, 50))
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert total == 10**8
    assert first[0].ids[0] == 0 and sum(len(t.ids) for t in first) == 50 * 1024
    assert peak < 20 * 2**20  # a list of 1e8 ids alone would be several GB


def test_a_resumed_plan_skips_exactly_the_stored_ids_of_a_neighbourhood_run():
    from grasplens.runner import Neighbourhood

    config = RunConfig(objects=("box",), contexts=("free_float",)).with_neighbourhood(
        Neighbourhood(parents=(3, 8), k=4)
    )
    plan = config.resolve()
    ids = np.asarray(config.hypothesis_ids())
    assert plan.identity()["hypothesis_ids"] == ids.tolist()
    stored = {("box", "parallel_jaw", "c0", "free_float"): {int(ids[0]), int(ids[5]), 10**12}}
    total, tasks = plan_batches(plan, stored, workers=1)
    planned = [i for t in tasks for i in t.ids]
    assert total == len(planned) == len(ids) - 2
    assert sorted(planned) == sorted(set(ids.tolist()) - {int(ids[0]), int(ids[5])})


@pytest.mark.parametrize(
    ("option", "value"), [("--seed", str(2**63)), ("--hypotheses", str(10**9 + 1))]
)
def test_cli_bounds_are_one_line_errors_before_anything_is_simulated(
    tmp_path, capsys, option, value
):
    from grasplens.cli import main

    out = tmp_path / "db"
    assert main(["simulate", "box", option, value, "--out", str(out), "--no-progress"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and value in err and "is not in the range" in err
    assert not out.exists()


def _urdf(folder: Path, mass: str = "0.2") -> Path:
    """A one-link URDF naming a 4 cm box mesh beside it, with an inertial of ``mass`` kg."""
    _box_stl(folder / "meshes" / "part.stl")
    path = folder / "part.urdf"
    path.write_text(
        f'<robot name="part"><link name="base"><inertial><mass value="{mass}"/>'
        '<inertia ixx="5e-5" ixy="0" ixz="0" iyy="5e-5" iyz="0" izz="5e-5"/></inertial>'
        '<visual><geometry><mesh filename="meshes/part.stl"/></geometry></visual></link></robot>'
    )
    return path


def test_run_json_records_each_objects_mass_and_where_it_came_from(tmp_path):
    urdf = _urdf(tmp_path / "obj")
    config = RunConfig(objects=("box", str(urdf)), hypotheses=5, decomposition="hull")
    simulate(config, tmp_path / "db", workers=1)
    inputs = json.loads((tmp_path / "db" / "run.json").read_text())["plan"]["inputs"]
    box, file, mesh = inputs
    assert (box["role"], box["mass_source"], box["path"]) == ("object mesh", "density", None)
    assert box["mass_kg"] == pytest.approx(500 * 0.05 * 0.15 * 0.2)  # the built-in box
    assert (file["role"], file["name"], file["path"]) == ("object file", "part", str(urdf))
    assert (file["mass_kg"], file["mass_source"], file["sha256"]) == (0.2, "file",
                                                                     file_sha256(urdf))  # fmt: skip
    stl = urdf.parent / "meshes" / "part.stl"
    assert (mesh["role"], mesh["path"], mesh["sha256"]) == ("object mesh", str(stl),
                                                            file_sha256(stl))  # fmt: skip
    given = RunConfig(objects=("box",), hypotheses=5, mass=0.3)
    simulate(given, tmp_path / "db2", workers=1)
    (entry,) = json.loads((tmp_path / "db2" / "run.json").read_text())["plan"]["inputs"]
    assert (entry["mass_kg"], entry["mass_source"]) == (0.3, "user")


@pytest.mark.parametrize("edit", ["object file", "object mesh"])
def test_an_edited_urdf_or_the_mesh_it_names_does_not_resume(tmp_path, edit):
    urdf = _urdf(tmp_path / "obj")
    out = tmp_path / "db"
    config = RunConfig(objects=(str(urdf),), hypotheses=10, decomposition="hull")
    simulate(config, out, workers=1)
    before = read(out)
    if edit == "object file":
        _urdf(tmp_path / "obj", mass="0.25")
        changed = urdf
    else:
        changed = _box_stl(urdf.parent / "meshes" / "part.stl", extents=(0.04, 0.04, 0.05))
    with pytest.raises(ConfigError, match=re.escape(f"{edit} {str(changed)!r} changed since")):
        simulate(config, out, workers=1)
    assert len(read(out)) == len(before)


# --- every check before OUT is touched -----------------------------------------------------
def test_a_stable_pose_the_object_lacks_is_refused_before_out_is_created(tmp_path):
    config = RunConfig(objects=("box",), contexts=("free_float", "table:999"), hypotheses=2)
    message = "context 'table:999': object 'box' has 6 stable poses; expected an index from 0 to 5"
    with pytest.raises(ConfigError, match=re.escape(message)):
        simulate(config, tmp_path / "db", workers=1)
    assert not (tmp_path / "db").exists()


def test_a_context_files_stable_pose_is_refused_naming_the_file_and_key(tmp_path):
    path = tmp_path / "far.toml"
    path.write_text('name = "far"\nplacement = { stable_pose = 999 }\n')
    config = RunConfig(objects=("box",), contexts=(str(path),), hypotheses=2)
    message = (
        f"context file {str(path)!r}: placement.stable_pose = 999: object 'box' has 6 stable "
        "poses; expected an index from 0 to 5"
    )
    with pytest.raises(ConfigError, match=re.escape(message)):
        simulate(config, tmp_path / "db", workers=1)
    assert not (tmp_path / "db").exists()


def test_a_name_the_database_cannot_store_is_refused_before_out_is_created(tmp_path):
    mesh = _box_stl(tmp_path / "__HIVE_DEFAULT_PARTITION__.stl")
    config = RunConfig(objects=(str(mesh),), hypotheses=2, mass=0.1, decomposition="hull")
    with pytest.raises(GraspLensError, match="'__HIVE_DEFAULT_PARTITION__' cannot be a partition"):
        simulate(config, tmp_path / "db", workers=1)
    assert not (tmp_path / "db").exists()


def test_a_scene_that_cannot_be_built_is_refused_before_out_is_created(tmp_path):
    # An element named like a gripper geom: MuJoCo refuses the scene, not a worker mid-run.
    path = tmp_path / "palm.toml"
    path.write_text('name = "palmy"\n[[elements]]\ntype = "box"\nname = "palm"\n'
                    "size = [0.01, 0.01, 0.01]\npose = { position = [2, 2, 2] }\n")  # fmt: skip
    config = RunConfig(objects=("box",), contexts=(str(path),), hypotheses=2)
    with pytest.raises(SimulationError, match="context 'palmy': .*repeated name 'palm'"):
        simulate(config, tmp_path / "db", workers=1)
    assert not (tmp_path / "db").exists()


def test_a_refused_plan_shows_its_error_without_the_warnings_of_loading_it(tmp_path):
    mesh = _box_stl(tmp_path / "part.stl")  # no mass in the file: a MassGuessWarning
    bad = RunConfig(objects=(str(mesh),), contexts=("table:999",), hypotheses=2,
                    decomposition="hull")  # fmt: skip
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        with pytest.raises(ConfigError, match="table:999"):
            simulate(bad, tmp_path / "db", workers=1)
    assert [str(w.message) for w in caught] == []
    good = RunConfig(objects=(str(mesh),), hypotheses=2, decomposition="hull")
    with pytest.warns(MassGuessWarning, match="object 'part' has no mass in its file"):
        simulate(good, tmp_path / "db", workers=1)

"""Whole runs: same seed → same database, any number of workers, resume after a kill."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import threading
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from grasplens.database import read, read_run_config
from grasplens.errors import ConfigError, DatabaseError, IncompleteDatabaseWarning
from grasplens.runner import RunConfig, plan_batches, simulate
from grasplens.runner.local import MAX_BATCH, MIN_BATCH, start_method

CONTEXTS = ("free_float", "table:0")
YCB = Path(__file__).resolve().parents[2] / ".." / "shared" / "data" / "ycb"
# Everything a trial records except how long the machine took.
VOLATILE = ["wall_time"]


def _frame(out: Path) -> pd.DataFrame:
    return read(out).drop(columns=VOLATILE).reset_index(drop=True)


def _config(**kw) -> RunConfig:
    return RunConfig(**{"objects": ("mug",), "contexts": CONTEXTS, "hypotheses": 150, **kw})


def test_same_seed_gives_the_same_database(tmp_path):
    simulate(_config(), tmp_path / "a", workers=1)
    simulate(_config(), tmp_path / "b", workers=1)
    a, b = _frame(tmp_path / "a"), _frame(tmp_path / "b")
    assert len(a) == 2 * 150
    pd.testing.assert_frame_equal(a, b)
    c = _frame_of(tmp_path / "c", _config(seed=1))
    assert not np.array_equal(a.pos_x.to_numpy(), c.pos_x.to_numpy())


def _frame_of(out, config):
    simulate(config, out, workers=1)
    return _frame(out)


@pytest.mark.parametrize("method", ["fork", "spawn"])
def test_results_do_not_depend_on_the_number_of_workers(tmp_path, monkeypatch, method):
    simulate(_config(), tmp_path / "one", workers=1)
    monkeypatch.setenv("GRASPLENS_START_METHOD", method)
    stats = simulate(_config(), tmp_path / "two", workers=2)
    assert stats.done == 300
    pd.testing.assert_frame_equal(_frame(tmp_path / "one"), _frame(tmp_path / "two"))


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="fork is the default on Linux")
def test_workers_fork_unless_another_python_thread_runs(monkeypatch):
    monkeypatch.delenv("GRASPLENS_START_METHOD", raising=False)
    assert start_method() == "fork"
    stop = threading.Event()
    thread = threading.Thread(target=stop.wait)
    thread.start()
    try:
        assert start_method() == "spawn"
    finally:
        stop.set()
        thread.join()


def test_an_unknown_start_method_is_refused_with_the_choices(monkeypatch):
    monkeypatch.setenv("GRASPLENS_START_METHOD", "thread")
    with pytest.raises(ConfigError, match=r"GRASPLENS_START_METHOD='thread'; expected one of fork"):
        start_method()
    monkeypatch.setenv("GRASPLENS_START_METHOD", "spawn")
    assert start_method() == "spawn"


def test_rerun_resumes_without_duplicates(tmp_path):
    out = tmp_path / "db"
    first = simulate(_config(hypotheses=60), out, workers=1)
    again = simulate(_config(hypotheses=60), out, workers=1)
    assert (first.done, first.skipped) == (120, 0)
    assert (again.planned, again.done, again.skipped) == (0, 0, 120)
    df = read(out)
    assert len(df) == 120
    assert not df.duplicated(["context", "hypothesis_id"]).any()
    assert read_run_config(out)["seed"] == 0


def test_a_different_configuration_on_the_same_folder_is_refused(tmp_path):
    out = tmp_path / "db"
    simulate(_config(hypotheses=20), out, workers=1)
    with pytest.raises(DatabaseError, match="seed"):
        simulate(_config(hypotheses=20, seed=5), out, workers=1)
    with pytest.raises(DatabaseError, match="friction"):
        simulate(_config(hypotheses=20, friction=0.2), out, workers=1)
    assert len(read(out)) == 40  # what was stored is untouched


def test_plan_skips_stored_ids_and_covers_the_rest_once():
    config = _config(hypotheses=300)
    stored = {("mug", "parallel_jaw", "c0", "free_float"): set(range(0, 300, 2))}
    total, tasks = plan_batches(config.resolve(), stored, workers=2)
    ids = {}
    for t in tasks:
        ids.setdefault(t.context, []).extend(t.ids)
    assert sorted(ids["free_float"]) == list(range(1, 300, 2))
    assert sorted(ids["table:0"]) == list(range(300))
    assert total == 150 + 300


def test_tasks_shrink_towards_the_end_so_workers_finish_together():
    config = _config(hypotheses=20000, contexts=("table:0",))
    sizes = [len(t.ids) for t in plan_batches(config.resolve(), {}, workers=2)[1]]
    assert sum(sizes) == 20000
    assert sizes[0] == MAX_BATCH and max(sizes) == MAX_BATCH
    assert sizes[:-1] == sorted(sizes[:-1], reverse=True)  # the last one takes what is left
    assert sizes[-2] == MIN_BATCH
    # One worker has nothing to balance: full batches only.
    one = [len(t.ids) for t in plan_batches(config.resolve(), {}, workers=1)[1]]
    assert one == [MAX_BATCH] * 19 + [20000 - 19 * MAX_BATCH]


_KILLED_RUN = textwrap.dedent(
    """
    import sys
    from grasplens.runner import RunConfig, simulate
    if __name__ == "__main__":
        config = RunConfig(objects=("mug",), contexts=("free_float", "table:0"), hypotheses=4000)
        simulate(config, sys.argv[1], workers=int(sys.argv[2]), flush_rows=1, flush_seconds=0.0)
    """
)


@pytest.mark.parametrize("workers", [1, 2])
def test_sigkill_mid_run_then_rerun_gives_the_uninterrupted_rows(tmp_path, workers):
    # With 2 workers the worker processes write, and die with the main process.
    script = tmp_path / "run.py"
    script.write_text(_KILLED_RUN)
    out = tmp_path / "killed"
    proc = subprocess.Popen([sys.executable, str(script), str(out), str(workers)])
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            parts = list((out / "trials").rglob("part-*.parquet")) if out.exists() else []
            if len(parts) >= 2:  # of 8 batches: the kill lands mid-run
                break
            time.sleep(0.005)
        else:
            pytest.fail("the run wrote nothing within 60 s")
        os.kill(proc.pid, signal.SIGKILL)
    finally:
        proc.wait()
    assert proc.returncode == -signal.SIGKILL
    with pytest.warns(IncompleteDatabaseWarning, match="of 8,000 planned trials stored"):
        partial = read(out)  # the dataset still opens after the kill
    assert 0 < len(partial) < 8000
    assert not partial.duplicated(["context", "hypothesis_id"]).any()

    config = RunConfig(objects=("mug",), contexts=("free_float", "table:0"), hypotheses=4000)
    stats = simulate(config, out, workers=1)
    assert stats.skipped == len(partial)
    simulate(config, tmp_path / "clean", workers=1)
    pd.testing.assert_frame_equal(_frame(out), _frame(tmp_path / "clean"))


def test_bad_configuration_values_are_refused_before_anything_runs():
    with pytest.raises(ConfigError, match="hypotheses=0"):
        _config(hypotheses=0)
    with pytest.raises(ConfigError, match="are both .table:0.; give each context once"):
        _config(contexts=("table:0", "table:0"))
    with pytest.raises(ConfigError, match="unknown context 'wall'"):
        _config(contexts=("wall",))
    with pytest.raises(ConfigError, match="friction=-1"):
        _config(friction=-1.0)
    with pytest.raises(ConfigError, match="mass 0.0 is invalid"):
        _config(mass=0.0)
    with pytest.raises(ConfigError, match="seed=-3"):
        _config(seed=-3)
    with pytest.raises(ConfigError, match="at least one object"):
        _config(objects=())


def test_ycb_mesh_loads_as_stored_and_simulates(tmp_path):
    mesh = YCB / "YcbCrackerBox" / "textured_simple_reoriented.obj"
    if not mesh.exists():
        pytest.skip(f"YCB test meshes not found at {YCB} (shared/ folder absent)")
    config = RunConfig(objects=(str(mesh),), contexts=CONTEXTS, hypotheses=300, seed=2)
    simulate(config, tmp_path / "ycb", workers=1)
    df = read(tmp_path / "ycb")
    assert set(df.object) == {"YcbCrackerBox"}
    assert len(df) == 600
    simulated = df[~df.outcome.isin(["collision", "object_collision"])]
    assert len(simulated) > 0
    assert (df.outcome == "sim_failure").sum() == 0


def test_a_mesh_edited_between_two_runs_in_one_process_is_reloaded(tmp_path):
    import trimesh

    path = tmp_path / "part.obj"
    config = RunConfig(objects=(str(path),), contexts=("free_float",), hypotheses=40)
    extents = []
    for size in (0.04, 0.08):
        trimesh.creation.box(extents=(size, size, size)).export(path)
        simulate(config, tmp_path / f"db{size}", workers=1)
        surface = read(tmp_path / f"db{size}")[["surface_x", "surface_y", "surface_z"]]
        extents.append(float(surface.abs().to_numpy().max()))
    assert extents == pytest.approx([0.02, 0.04], abs=1e-6)


def test_run_json_lists_every_backend_that_wrote_the_folder(tmp_path):
    import json

    from grasplens.runner.local import _run_tasks

    out = tmp_path / "db"
    simulate(_config(hypotheses=10), out, workers=1)
    assert json.loads((out / "run.json").read_text())["backends"] == ["local"]

    def other(plan, tasks, workers):  # another backend: the same batches, named otherwise
        return _run_tasks(plan, tasks, workers)

    other.name = "custom"
    simulate(_config(hypotheses=10), out, workers=1, execute_tasks=other)
    simulate(_config(hypotheses=10), out, workers=1)
    assert json.loads((out / "run.json").read_text())["backends"] == ["local", "custom"]

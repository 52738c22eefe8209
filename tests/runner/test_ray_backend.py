"""The Ray backend: same outcomes as the local backend, a dying task is retried, clear errors."""

from __future__ import annotations

import os
import sys

import pandas as pd
import pytest

from grasplens.database import read
from grasplens.errors import ConfigError, GraspLensError, IncompleteDatabaseWarning, MeshError
from grasplens.runner import RunConfig, simulate
from grasplens.runner.worker import execute

ray = pytest.importorskip("ray", reason="the Ray backend needs 'pip install grasplens[ray]'")

CONFIG = RunConfig(objects=("mug",), contexts=("free_float", "table:0"), hypotheses=200)
SMALL = RunConfig(objects=("box",), hypotheses=4)  # one batch: a failing task fails alone


def test_an_address_that_is_not_one_is_refused_saying_what_an_address_is(tmp_path):
    # Runs before the module's shared instance starts: the backend only calls ray.init when
    # this process has no Ray instance yet.
    assert not ray.is_initialized()
    with pytest.raises(
        GraspLensError,
        match=r"cannot start Ray on localhost: .*localhost; expected a running cluster's address",
    ):
        simulate(SMALL, tmp_path / "ray", workers=1, backend="ray", address="localhost")


@pytest.fixture(scope="module")
def local_ray():
    os.environ.setdefault("RAY_AUTH_MODE", "disabled")
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    yield
    ray.shutdown()


def _rows(out):
    return read(out).drop(columns=["wall_time"]).reset_index(drop=True)


def test_ray_gives_the_same_rows_as_local(tmp_path, local_ray):
    simulate(CONFIG, tmp_path / "local", workers=1)
    stats = simulate(CONFIG, tmp_path / "ray", workers=2, backend="ray")
    assert stats.done == 400
    pd.testing.assert_frame_equal(_rows(tmp_path / "local"), _rows(tmp_path / "ray"))


def test_a_task_whose_worker_dies_is_retried_and_nothing_is_lost(tmp_path, local_ray):
    from grasplens.runner.ray_backend import RayBackend

    marker = tmp_path / "died-once"

    def dies_once(plan, task):
        # The first task to run kills its worker process outright, as an OOM kill would.
        if not marker.exists():
            marker.write_text("x")
            os._exit(1)
        return execute(plan, task)

    stats = simulate(
        CONFIG, tmp_path / "ray", workers=2, execute_tasks=RayBackend(execute=dies_once)
    )
    assert marker.exists()
    assert stats.done == 400
    df = read(tmp_path / "ray")
    assert len(df) == 400
    assert not df.duplicated(["context", "hypothesis_id"]).any()
    simulate(CONFIG, tmp_path / "local", workers=1)
    pd.testing.assert_frame_equal(_rows(tmp_path / "local"), _rows(tmp_path / "ray"))


def test_a_task_that_raises_stops_the_run_with_its_own_exception(tmp_path, local_ray):
    from grasplens.runner.ray_backend import RayBackend

    def raises(plan, task):
        raise MeshError("mesh 'part.obj' is gone from this node")

    backend = RayBackend(execute=raises)
    with pytest.raises(MeshError, match=r"^mesh 'part\.obj' is gone from this node$") as info:
        simulate(SMALL, tmp_path / "ray", workers=1, execute_tasks=backend)
    # The task's own error, as the local backend raises it: not wrapped, not retried.
    assert type(info.value) is MeshError


def test_a_worker_that_dies_every_time_fails_after_the_retries(tmp_path, local_ray):
    from grasplens.runner.ray_backend import RayBackend

    def dies(plan, task):
        os._exit(1)

    backend = RayBackend(execute=dies, retries=0)
    with pytest.raises(GraspLensError, match=r"a Ray task failed after 0 retries: .*worker died"):
        simulate(SMALL, tmp_path / "ray", workers=1, execute_tasks=backend)


def test_an_interrupted_ray_run_writes_the_batches_it_received(tmp_path, local_ray):
    def interrupt(done, total):
        if done > 0:
            raise KeyboardInterrupt

    out = tmp_path / "ray"
    with pytest.raises(KeyboardInterrupt):  # every row would wait in the buffer until the end
        simulate(CONFIG, out, workers=2, backend="ray", progress=interrupt, flush_seconds=1e9)
    with pytest.warns(IncompleteDatabaseWarning, match=r"of 400 planned trials stored"):
        written = read(out)
    assert 0 < len(written) < 400
    simulate(CONFIG, out, workers=2, backend="ray")
    simulate(CONFIG, tmp_path / "local", workers=1)
    pd.testing.assert_frame_equal(_rows(tmp_path / "local"), _rows(out))


def test_unknown_backend_and_address_without_ray_are_refused(tmp_path):
    with pytest.raises(ConfigError, match="unknown backend 'dask'; expected one of local, ray"):
        simulate(CONFIG, tmp_path / "x", backend="dask")
    with pytest.raises(ConfigError, match="--address 'auto' needs --backend ray"):
        simulate(CONFIG, tmp_path / "x", address="auto")


def test_missing_ray_says_how_to_install_it(monkeypatch):
    from grasplens.runner.ray_backend import import_ray

    monkeypatch.setitem(sys.modules, "ray", None)  # import ray now raises ImportError
    with pytest.raises(ConfigError, match=r"pip install 'grasplens\[ray\]'"):
        import_ray()

"""The Ray backend: same outcomes as the local backend, a dying task is retried, clear errors."""

from __future__ import annotations

import os
import sys

import pandas as pd
import pytest

from grasplens.database import read
from grasplens.errors import ConfigError
from grasplens.runner import RunConfig, simulate
from grasplens.runner.worker import execute

ray = pytest.importorskip("ray", reason="the Ray backend needs 'pip install grasplens[ray]'")

CONFIG = RunConfig(objects=("mug",), contexts=("free_float", "table:0"), hypotheses=200)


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

    def dies_once(config_json, task):
        # The first task to run kills its worker process outright, as an OOM kill would.
        if not marker.exists():
            marker.write_text("x")
            os._exit(1)
        return execute(config_json, task)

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

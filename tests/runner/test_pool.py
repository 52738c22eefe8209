"""The local pool's workers write their own rows: few files, failures stop the run, nothing lost."""

from __future__ import annotations

import multiprocessing as mp
import os
import signal
import subprocess
import sys
import textwrap

import pandas as pd
import pytest

import grasplens.runner.pool as pool
from grasplens.database import read
from grasplens.errors import GraspLensError, IncompleteDatabaseWarning
from grasplens.runner import RunConfig, simulate
from grasplens.runner.worker import execute

pytestmark = pytest.mark.skipif(
    not sys.platform.startswith("linux"), reason="the failing workers are set up by forking"
)

CONFIG = RunConfig(objects=("mug",), contexts=("free_float", "table:0"), hypotheses=300)


@pytest.fixture(autouse=True)
def _fork(monkeypatch):
    # Forked workers inherit what a test patches in this process.
    monkeypatch.setenv("GRASPLENS_START_METHOD", "fork")


def _rows(out):
    return read(out).drop(columns=["wall_time"]).reset_index(drop=True)


def _parts(out):
    return sorted((out / "trials").rglob("part-*.parquet"))


def _failing(kind: str, bad_id: int = 100):
    """execute, except that the batch holding hypothesis ``bad_id`` in table:0 fails."""

    def run(plan, task):
        if task.context == "table:0" and bad_id in task.ids:
            if kind == "dies":
                os._exit(3)  # as an out-of-memory kill would, without a word
            raise ValueError("boom")
        return execute(plan, task)

    return run


def test_each_worker_writes_its_rows_in_one_file_per_partition(tmp_path):
    stats = simulate(CONFIG, tmp_path / "db", workers=2)
    # Not one file per batch: each worker holds its rows until the run ends (flush_rows is far
    # above 600), so each of the 2 partitions has one file per worker.
    assert len(_parts(tmp_path / "db")) <= 2 * 2
    assert stats.done == 600 and sum(stats.outcomes.values()) == 600
    assert stats.peak_worker_rss > 50 * 2**20  # the workers' own figure, reported back
    simulate(CONFIG, tmp_path / "one", workers=1)
    pd.testing.assert_frame_equal(_rows(tmp_path / "db"), _rows(tmp_path / "one"))


def test_a_worker_that_raises_stops_the_run_with_its_error_and_keeps_what_was_written(
    tmp_path, monkeypatch
):
    monkeypatch.setattr(pool, "execute", _failing("raises"))
    out = tmp_path / "db"
    with pytest.raises(ValueError, match="boom") as info:
        simulate(CONFIG, out, workers=2, flush_rows=1)
    assert any("in worker process" in note for note in info.value.__notes__)
    with pytest.warns(IncompleteDatabaseWarning, match="planned trials stored"):
        written = read(out)
    assert 0 < len(written) < 600
    assert not written.duplicated(["context", "hypothesis_id"]).any()
    monkeypatch.undo()
    monkeypatch.setenv("GRASPLENS_START_METHOD", "fork")
    stats = simulate(CONFIG, out, workers=2)
    assert stats.skipped == len(written)
    simulate(CONFIG, tmp_path / "clean", workers=1)
    pd.testing.assert_frame_equal(_rows(out), _rows(tmp_path / "clean"))


def test_a_worker_that_dies_stops_the_run_naming_it_and_a_rerun_completes(tmp_path, monkeypatch):
    monkeypatch.setattr(pool, "execute", _failing("dies"))
    out = tmp_path / "db"
    with pytest.raises(GraspLensError, match=r"worker process \d+ died \(exit code 3\)"):
        simulate(CONFIG, out, workers=2, flush_rows=1)
    with pytest.warns(IncompleteDatabaseWarning, match="planned trials stored"):
        written = read(out)
    assert len(written) < 600
    assert not written.duplicated(["context", "hypothesis_id"]).any()
    monkeypatch.undo()
    monkeypatch.setenv("GRASPLENS_START_METHOD", "fork")
    simulate(CONFIG, out, workers=2)
    simulate(CONFIG, tmp_path / "clean", workers=1)
    pd.testing.assert_frame_equal(_rows(out), _rows(tmp_path / "clean"))


def test_a_worker_that_dies_with_tasks_still_queued_to_it_is_named(tmp_path, monkeypatch):
    # Each worker dies on its first task while the next one waits unread in its pipe, so the
    # main process reads a reset connection, not a clean end of file.
    def dies(plan, task):
        os._exit(3)

    monkeypatch.setattr(pool, "execute", dies)
    for attempt in range(5):
        with pytest.raises(GraspLensError, match=r"worker process \d+ died \(exit code 3\)"):
            simulate(CONFIG, tmp_path / f"db{attempt}", workers=2)


def test_an_error_that_cannot_be_pickled_arrives_as_its_text():
    class Local(Exception):  # a class defined in a function cannot be pickled
        pass

    portable = pool._portable(Local("lost detail"))
    assert isinstance(portable, GraspLensError)
    assert str(portable) == "Local: lost detail"
    kept = ValueError("fine")
    assert pool._portable(kept) is kept


class _Interrupt:
    """A progress callback that presses Ctrl-C once the first batch is done."""

    def __call__(self, done, total):
        if done > 0:
            raise KeyboardInterrupt


@pytest.mark.parametrize("workers", [1, 2])
def test_an_interrupted_run_writes_what_it_finished_and_leaves_no_worker_behind(tmp_path, workers):
    out = tmp_path / "db"
    # Nothing would be written before the end: every row waits in a buffer.
    try:
        simulate(CONFIG, out, workers=workers, progress=_Interrupt(), flush_seconds=1e9)
    except KeyboardInterrupt:
        alive = mp.active_children()  # while the traceback, which holds the run's frames, lives
    else:
        pytest.fail("the run was not interrupted")
    assert alive == []
    with pytest.warns(IncompleteDatabaseWarning, match="planned trials stored"):
        written = read(out)
    assert 0 < len(written) < 600
    assert not written.duplicated(["context", "hypothesis_id"]).any()
    stats = simulate(CONFIG, out, workers=workers)
    assert stats.skipped == len(written)
    simulate(CONFIG, tmp_path / "clean", workers=1)
    pd.testing.assert_frame_equal(_rows(out), _rows(tmp_path / "clean"))


_SIGINT_RUN = textwrap.dedent(
    """
    import sys
    from grasplens.runner import RunConfig, simulate

    def progress(done, total):
        if done:
            print("running", flush=True)

    if __name__ == "__main__":
        config = RunConfig(objects=("mug",), contexts=("free_float", "table:0"), hypotheses=4000)
        try:
            simulate(config, sys.argv[1], workers=2, progress=progress, flush_seconds=1e9)
        except KeyboardInterrupt:
            sys.exit(130)
    """
)


def test_ctrl_c_in_a_pool_run_writes_the_finished_batches(tmp_path):
    script = tmp_path / "run.py"
    script.write_text(_SIGINT_RUN)
    out = tmp_path / "db"
    proc = subprocess.Popen([sys.executable, str(script), str(out)], stdout=subprocess.PIPE)
    try:
        assert proc.stdout.readline() == b"running\n"
        proc.send_signal(signal.SIGINT)  # to the main process only; workers ignore it anyway
        assert proc.wait(timeout=60) == 130
    finally:
        proc.kill()
        proc.wait()
    with pytest.warns(IncompleteDatabaseWarning, match="planned trials stored"):
        written = read(out)
    assert 0 < len(written) < 8000
    assert not written.duplicated(["context", "hypothesis_id"]).any()

"""A parameter sweep under real kills and a second writer: a killed sweep (its process group, its
main process alone, or one worker) resumes to exactly the rows of an uninterrupted one, and a
sweep folder is written by one process at a time and refused where a grasp database is read."""

from __future__ import annotations

import dataclasses
import os
import re
import signal
import subprocess
import sys
import textwrap
import time
import warnings
from pathlib import Path

import pandas as pd
import pytest

import grasplens.cli.sweep  # noqa: F401  (registers the command until cli/__init__ imports it)
from grasplens.cli import main
from grasplens.database import read, summary, verify
from grasplens.database.layout import TEMP_PREFIX
from grasplens.database.sweep import SAMPLES_DIR, read_sweep
from grasplens.errors import DatabaseError, IncompleteDatabaseWarning
from grasplens.runner.sweep import BATCH, SweepConfig, run_sweep
from grasplens.sim.sweep import SweepSpace

LINUX = pytest.mark.skipif(sys.platform != "linux", reason="reads /proc; workers die with it")
CONFIG = SweepConfig(samples=5 * BATCH, seed=11)  # five batches: a kill after one lands mid-run

# Runs CONFIG into argv[1] with argv[2] workers (a child of the test, in its own session).
_SWEEP = textwrap.dedent(
    f"""
    import sys
    from grasplens.runner.sweep import SweepConfig, run_sweep
    if __name__ == "__main__":
        run_sweep(SweepConfig(samples={CONFIG.samples}, seed={CONFIG.seed}), sys.argv[1],
                  workers=int(sys.argv[2]))
    """
)

# Holds the lock of argv[1] until killed, having said so.
_HOLDER = textwrap.dedent(
    """
    import sys, time
    from grasplens.database import lock_run
    with lock_run(sys.argv[1]):
        print("locked", flush=True)
        time.sleep(120)
    """
)


@pytest.fixture(scope="module")
def whole(tmp_path_factory) -> pd.DataFrame:
    """CONFIG swept without interruption, one worker."""
    out = tmp_path_factory.mktemp("whole") / "sweep"
    run_sweep(CONFIG, out, workers=1)
    return read_sweep(out)


def _parts(out: Path) -> list[Path]:
    folder = out / SAMPLES_DIR
    return sorted(folder.glob("part-*.parquet")) if folder.is_dir() else []


def _start(out: Path, workers: int, stderr=subprocess.DEVNULL) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-c", _SWEEP, str(out), str(workers)],
        start_new_session=True,  # its own process group: the kill reaches the workers too
        stdout=subprocess.DEVNULL,
        stderr=stderr,
    )


def _wait_for_a_part(proc: subprocess.Popen, out: Path) -> None:
    deadline = time.monotonic() + 60
    while not _parts(out):
        if proc.poll() is not None or time.monotonic() > deadline:
            pytest.fail(f"the sweep wrote no part file (exit code {proc.poll()})")
        time.sleep(0.005)


def _kill_group(proc: subprocess.Popen) -> None:
    try:
        os.killpg(proc.pid, signal.SIGKILL)
    except ProcessLookupError:
        pass
    proc.wait(timeout=30)


def _assert_resumes_to(out: Path, whole: pd.DataFrame) -> None:
    """The killed folder: only whole files, then a resume gives exactly ``whole``."""
    with pytest.warns(IncompleteDatabaseWarning, match=f"of {CONFIG.samples} planned samples"):
        partial = read_sweep(out)  # what the kill left opens and verifies
    assert 0 < len(partial) < CONFIG.samples
    assert not partial["sample_id"].duplicated().any()
    pd.testing.assert_frame_equal(
        partial.reset_index(drop=True),
        whole[whole["sample_id"].isin(partial["sample_id"])].reset_index(drop=True),
    )
    stats = run_sweep(CONFIG, out, workers=1)
    assert (stats.skipped, stats.done) == (len(partial), CONFIG.samples - len(partial))
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # complete now: no IncompleteDatabaseWarning
        resumed = read_sweep(out)
    pd.testing.assert_frame_equal(resumed, whole)  # row for row, every column
    assert not [p for p in out.rglob("*") if p.name.startswith(TEMP_PREFIX)]


@pytest.mark.parametrize("workers", [1, 2])
def test_a_sweep_killed_mid_run_refuses_a_second_writer_and_resumes_to_the_same_rows(
    tmp_path, whole, workers
):
    out = tmp_path / "killed"
    proc = _start(out, workers)
    try:
        _wait_for_a_part(proc, out)
        if workers == 1:  # (four batches still to go leave time for the lock's 0.3 s retry)
            # While it runs, a second sweep of the same folder is refused at once, naming it.
            before = _parts(out)
            start = time.monotonic()
            with pytest.raises(DatabaseError, match=f"is being written by process {proc.pid} "):
                run_sweep(CONFIG, out, workers=1)
            assert time.monotonic() - start < 5
            assert set(before) <= set(_parts(out))  # the refused run removed nothing
    finally:
        _kill_group(proc)
    assert proc.returncode == -signal.SIGKILL
    _assert_resumes_to(out, whole)


@LINUX
def test_killing_the_main_process_alone_does_not_keep_the_folder_locked(tmp_path, whole):
    # `kill -9 <pid>` of the sweep: its forked workers must neither hold the folder's lock
    # (the resume right after would be refused, naming the dead process) nor live on.
    out = tmp_path / "killed"
    proc = _start(out, workers=2)
    try:
        _wait_for_a_part(proc, out)
        workers = _children(proc.pid)
        assert len(workers) == 2
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=30)
        _assert_resumes_to(out, whole)
        deadline = time.monotonic() + 10
        while any(map(_alive, workers)) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert not any(map(_alive, workers)), "orphaned workers live on"
    finally:
        _kill_group(proc)


def _stat(pid: int | str) -> list[str]:
    """State, ppid, ... of a process (Linux /proc; [] when it is gone)."""
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()
    except (FileNotFoundError, ProcessLookupError):
        return []


def _alive(pid: int) -> bool:
    state = _stat(pid)
    return bool(state) and state[0] != "Z"


def _children(pid: int) -> list[int]:
    """The live child processes of ``pid``."""
    kids = [int(p) for p in os.listdir("/proc") if p.isdigit() and _stat(p)[1:2] == [str(pid)]]
    return sorted(k for k in kids if _alive(k))


@LINUX
def test_a_killed_worker_stops_the_sweep_with_an_error_and_the_rest_resumes(tmp_path, whole):
    # An out-of-memory kill of one worker: the sweep must stop (not wait forever for the lost
    # batch while it holds the lock) and say so; a rerun then simulates the rest.
    out, log = tmp_path / "killed", tmp_path / "stderr.txt"
    with log.open("w") as stderr:
        proc = _start(out, workers=2, stderr=stderr)
    try:
        _wait_for_a_part(proc, out)
        os.kill(_children(proc.pid)[0], signal.SIGKILL)
        try:
            proc.wait(timeout=30)
        except subprocess.TimeoutExpired:
            pytest.fail("the sweep hangs after one of its workers was killed")
    finally:
        _kill_group(proc)
    assert proc.returncode == 1
    assert "SimulationError: a sweep worker process died" in log.read_text()
    _assert_resumes_to(out, whole)


def test_a_locked_folder_is_refused_at_once_naming_the_holder_and_nothing_is_written(
    tmp_path, capsys
):
    out = tmp_path / "sweep"
    holder = subprocess.Popen(
        [sys.executable, "-c", _HOLDER, str(out)], stdout=subprocess.PIPE, text=True
    )
    try:
        assert holder.stdout is not None and holder.stdout.readline().strip() == "locked"
        expected = re.escape(f"{str(out)!r} is being written by process {holder.pid} (started ")
        start = time.monotonic()
        with pytest.raises(DatabaseError, match=expected):
            run_sweep(CONFIG, out, workers=2)
        assert time.monotonic() - start < 5
        assert main(["sweep", "--out", str(out), "--samples", "64", "--no-progress"]) == 1
        assert f"is being written by process {holder.pid}" in capsys.readouterr().err
        assert sorted(p.name for p in out.iterdir()) == [".lock"]  # no run.json, no samples/
    finally:
        os.kill(holder.pid, signal.SIGKILL)
        holder.wait(timeout=10)


@pytest.fixture(scope="module")
def stored(tmp_path_factory) -> Path:
    """A finished two-sample sweep of seed 4."""
    out = tmp_path_factory.mktemp("stored") / "sweep"
    run_sweep(SweepConfig(samples=2, seed=4), out, workers=1)
    return out


@pytest.mark.parametrize(
    ("change", "key"),
    [
        ({"seed": 5}, r"'seed': 4 \(stored\) != 5 \(new\)"),
        ({"samples": 3}, r"'samples': 2 \(stored\) != 3 \(new\)"),
        (
            {"space": SweepSpace(friction_smooth=0.5)},
            r"'space\.friction_smooth': 0\.3 \(stored\) != 0\.5 \(new\)",
        ),
    ],
)
def test_another_configuration_on_a_sweep_folder_is_refused_naming_the_key(stored, change, key):
    files = sorted(p.relative_to(stored) for p in stored.rglob("*"))
    run_json = (stored / "run.json").read_bytes()
    with pytest.raises(DatabaseError, match=f"different configuration; differing keys: {key}"):
        run_sweep(dataclasses.replace(SweepConfig(samples=2, seed=4), **change), stored)
    assert sorted(p.relative_to(stored) for p in stored.rglob("*")) == files
    assert (stored / "run.json").read_bytes() == run_json


def test_a_sweep_folder_read_as_a_grasp_database_says_what_it_is(stored, capsys):
    expected = (
        re.escape(f"{str(stored)!r} is a parameter-sweep folder (written by `grasplens sweep`)")
        + ".*grasplens.database.sweep.read_sweep.*grasplens train-fnn"
    )
    for reader in (read, summary, verify):
        with pytest.raises(DatabaseError, match=expected):
            reader(stored)
    for command in ("summary", "verify"):
        assert main(["db", command, str(stored)]) == 1
        printed = capsys.readouterr()
        assert "is a parameter-sweep folder" in printed.err and printed.out == ""

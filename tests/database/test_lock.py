"""The write lock of an output folder: one writer at a time, across real processes and kills."""

from __future__ import annotations

import multiprocessing as mp
import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import textwrap
import threading
import time
from pathlib import Path

import pytest

from grasplens.database import lock_run, open_run, read, verify, write_batch
from grasplens.database.layout import LOCK_FILE, TEMP_PREFIX, partition_dir
from grasplens.database.lock import LockInfo, holds_lock, writer_of
from grasplens.errors import DatabaseError

# Takes the lock of argv[1] (and, with argv[2] == "temp", leaves a temp file as a writer does
# mid-write), says so, and holds it until killed.
_HOLDER = textwrap.dedent(
    """
    import sys, time
    from grasplens.database import lock_run, open_run
    from grasplens.database.layout import partition_dir, TEMP_PREFIX

    out = sys.argv[1]
    with lock_run(out):
        if sys.argv[2] == "temp":
            open_run(out, {"seed": 7})
            folder = partition_dir(out, "mug", "pg70", "table:0")
            folder.mkdir(parents=True, exist_ok=True)
            (folder / (TEMP_PREFIX + "part-0-livewrit.parquet")).write_bytes(b"PAR1 in flight")
        print("locked", flush=True)
        time.sleep(120)
    """
)

# Tries the lock of argv[1] once and prints what happened.
_TRY = textwrap.dedent(
    """
    import sys
    from grasplens.database import lock_run
    from grasplens.errors import DatabaseError

    try:
        with lock_run(sys.argv[1]):
            print("acquired")
    except DatabaseError as exc:
        print("refused:", exc)
    """
)


def _holder(out: Path, mode: str = "plain") -> subprocess.Popen:
    child = subprocess.Popen(
        [sys.executable, "-c", _HOLDER, str(out), mode], stdout=subprocess.PIPE, text=True
    )
    assert child.stdout is not None
    assert child.stdout.readline().strip() == "locked"
    return child


def _kill(child: subprocess.Popen) -> None:
    os.kill(child.pid, signal.SIGKILL)
    child.wait(timeout=10)
    assert child.returncode == -signal.SIGKILL


def _try_in_another_process(out: Path) -> str:
    result = subprocess.run(
        [sys.executable, "-c", _TRY, str(out)], capture_output=True, text=True, timeout=60
    )
    assert result.returncode == 0, result.stderr
    return result.stdout.strip()


def test_second_writer_is_refused_naming_the_holder_and_a_sigkill_frees_the_lock(
    tmp_path: Path,
) -> None:
    out = tmp_path / "db"
    child = _holder(out)
    try:
        expected = (
            re.escape(f"{str(out)!r} is being written by process {child.pid} (started ")
            + r"\d{4}-\d\d-\d\dT[^)]*\); wait for it to finish or choose another --out$"
        )
        with pytest.raises(DatabaseError, match=expected):
            with lock_run(out):
                pytest.fail("a second writer got the lock")
        info = writer_of(out)
        assert info is not None and (info.pid, info.host) == (child.pid, socket.gethostname())
    finally:
        _kill(child)
    # The kernel dropped the dead holder's lock: the next run is not blocked by a stale file.
    assert (out / LOCK_FILE).is_file()
    assert writer_of(out) is None
    with lock_run(out) as path:
        assert path == Path(os.path.realpath(out)) / LOCK_FILE
        assert holds_lock(out)
    assert not holds_lock(out)


def test_a_refused_writer_stores_nothing(tmp_path: Path, config, make_row) -> None:
    out = tmp_path / "db"
    child = _holder(out)
    try:
        with pytest.raises(DatabaseError, match="is being written by process"):
            with lock_run(out):
                open_run(out, config)
                write_batch(out, [make_row(0)])
        assert not (out / "run.json").exists()
        assert not (out / "trials").exists()
    finally:
        _kill(child)


def test_lock_is_released_on_keyboard_interrupt_and_on_error(tmp_path: Path) -> None:
    for exc in (KeyboardInterrupt, RuntimeError):
        with pytest.raises(exc):
            with lock_run(tmp_path):
                assert _try_in_another_process(tmp_path).startswith("refused: ")
                raise exc
        assert _try_in_another_process(tmp_path) == "acquired"


def test_lock_is_reentrant_in_one_thread_but_refuses_another_thread(tmp_path: Path) -> None:
    refused: list[str] = []

    def other_thread() -> None:
        try:
            with lock_run(tmp_path):
                refused.append("acquired")
        except DatabaseError as exc:
            refused.append(str(exc))

    with lock_run(tmp_path):
        with lock_run(tmp_path):
            assert holds_lock(tmp_path)
        assert holds_lock(tmp_path)  # the inner block does not release the outer lock
        thread = threading.Thread(target=other_thread)
        thread.start()
        thread.join()
    assert len(refused) == 1 and f"by process {os.getpid()}" in refused[0]
    assert _try_in_another_process(tmp_path) == "acquired"


def _forked_worker(out: str, ready, stop) -> None:
    # What a pool worker does: write its rows, never touching the lock.
    row = {"hypothesis_id": 5, "object": "mug", "gripper": "pg70", "preshape": "default"}
    write_batch(out, [{**row, "context": "table:0", "outcome": "success"}])
    ready.set()
    stop.wait(60)


def test_forked_workers_write_under_the_main_process_lock_and_do_not_keep_it(
    tmp_path: Path, config
) -> None:
    context = mp.get_context("fork")
    ready, stop = context.Event(), context.Event()
    with lock_run(tmp_path):
        open_run(tmp_path, config)
        worker = context.Process(target=_forked_worker, args=(str(tmp_path), ready, stop))
        worker.start()
        try:
            assert ready.wait(30)
            assert _try_in_another_process(tmp_path).startswith("refused: ")
        except BaseException:
            stop.set()
            worker.join(10)
            raise
    try:
        # The worker still lives and still has the lock file open (inherited by the fork), yet
        # the lock went with the main process's release.
        assert worker.is_alive()
        assert _try_in_another_process(tmp_path) == "acquired"
    finally:
        stop.set()
        worker.join(30)
    assert list(read(tmp_path)["hypothesis_id"]) == [5]


def test_open_run_keeps_the_temp_files_of_a_live_writer(tmp_path: Path) -> None:
    out, config = tmp_path / "db", {"seed": 7}  # the holder's configuration
    child = _holder(out, "temp")
    temp = partition_dir(out, "mug", "pg70", "table:0") / f"{TEMP_PREFIX}part-0-livewrit.parquet"
    try:
        assert temp.is_file()
        assert open_run(out, config).resumed
        assert temp.is_file(), "open_run deleted a file another live writer is writing"
    finally:
        _kill(child)
    # The writer is dead now: what it left half-written is a leftover, removed on resume.
    assert open_run(out, config).resumed
    assert not temp.exists()


def test_lock_on_a_folder_that_is_not_a_grasplens_output_is_refused(tmp_path: Path) -> None:
    (tmp_path / "notes.txt").write_text("mine")
    with pytest.raises(DatabaseError, match="not empty and has no run.json"):
        with lock_run(tmp_path):
            pass
    assert not (tmp_path / LOCK_FILE).exists()
    (tmp_path / "file").write_text("x")
    with pytest.raises(DatabaseError, match="exists and is not a folder"):
        with lock_run(tmp_path / "file"):
            pass


def test_a_lock_file_that_cannot_be_opened_is_named(tmp_path: Path) -> None:
    # A symlink in place of the lock file is never followed.
    (tmp_path / LOCK_FILE).symlink_to(tmp_path / "elsewhere")
    expected = re.escape(f"cannot create the lock file {str(tmp_path / LOCK_FILE)!r}: ")
    with pytest.raises(DatabaseError, match=expected + ".*expected a writable output folder"):
        with lock_run(tmp_path):
            pass
    assert not (tmp_path / "elsewhere").exists()


def test_lock_info_names_another_host_and_an_unrecorded_holder() -> None:
    assert LockInfo(12, "far-away", "2024-01-01T00:00:00+00:00").describe() == (
        "process 12 on host 'far-away' (started 2024-01-01T00:00:00+00:00)"
    )
    assert LockInfo(None, None, None).describe() == (
        "another process (it has not recorded its id yet)"
    )


def test_verify_names_the_process_writing_the_database_now(tmp_path: Path) -> None:
    out = tmp_path / "db"
    child = _holder(out, "temp")
    try:
        report = verify(out)
        assert report.writer == f"process {child.pid} (started {writer_of(out).started})"
        assert f"being written now by process {child.pid}" in report.to_text()
        assert report.ok  # its temp file is hidden from readers, not a problem
    finally:
        _kill(child)
    assert verify(out).writer is None


# ------------------------------------------------------------ a lock file deleted during a run
# Writes ids 0..4 of one context under the lock, says so, waits for argv[2] to appear, writes
# ids 5..9 and ends: a run whose lock file a user deletes in between.
_RUN = textwrap.dedent(
    """
    import sys, time
    from pathlib import Path
    from grasplens.database import lock_run, open_run, write_batch

    out, go = sys.argv[1], Path(sys.argv[2])
    plan = {"objects": ["mug"], "gripper": "pg70", "preshapes": ["default"],
            "contexts": ["table:0"], "hypotheses": 10, "hypothesis_ids": None}

    def rows(ids):
        return [{"hypothesis_id": i, "object": "mug", "gripper": "pg70", "preshape": "default",
                 "context": "table:0", "outcome": "success"} for i in ids]

    with lock_run(out):
        open_run(out, {"seed": 7}, plan=plan)
        write_batch(out, rows(range(5)))
        print("half", flush=True)
        while not go.exists():
            time.sleep(0.02)
        write_batch(out, rows(range(5, 10)))
    print("done", flush=True)
    """
)

# A second writer of the same run: takes the lock, opens the run and writes all ten ids.
_SECOND = textwrap.dedent(
    """
    import sys
    from grasplens.database import lock_run, open_run, write_batch
    from grasplens.errors import DatabaseError

    out = sys.argv[1]
    plan = {"objects": ["mug"], "gripper": "pg70", "preshapes": ["default"],
            "contexts": ["table:0"], "hypotheses": 10, "hypothesis_ids": None}
    try:
        with lock_run(out):
            open_run(out, {"seed": 7}, plan=plan)
            write_batch(out, [{"hypothesis_id": i, "object": "mug", "gripper": "pg70",
                               "preshape": "default", "context": "table:0",
                               "outcome": "failure_missed"} for i in range(10)])
            print("wrote")
    except DatabaseError as exc:
        print("refused:", exc)
    """
)


def _files_of(out: Path) -> list[tuple[str, int]]:
    return sorted(
        (str(p.relative_to(out)), p.stat().st_size) for p in out.rglob("*") if p.is_file()
    )


def test_deleting_the_lock_file_during_a_run_lets_no_second_writer_in(tmp_path: Path) -> None:
    out, go = tmp_path / "db", tmp_path / "go"
    first = subprocess.Popen(
        [sys.executable, "-c", _RUN, str(out), str(go)], stdout=subprocess.PIPE, text=True
    )
    try:
        assert first.stdout is not None and first.stdout.readline().strip() == "half"
        (out / LOCK_FILE).unlink()  # what `rm OUT/.lock` does during a run
        before = _files_of(out)
        second = subprocess.run(
            [sys.executable, "-c", _SECOND, str(out)], capture_output=True, text=True, timeout=60
        )
        assert second.returncode == 0, second.stderr
        assert second.stdout.strip() == (
            f"refused: {str(out)!r} is being written by another process (its lock file .lock "
            "was deleted, so it is not named); wait for it to finish or choose another --out"
        )
        assert _files_of(out) == before  # the refused writer stored nothing, made no lock file
        info = writer_of(out)
        assert info is not None and info.deleted
        go.touch()
        assert first.stdout.readline().strip() == "done"
    finally:
        first.kill()
        first.wait(timeout=10)
    report = verify(out)
    assert report.duplicate_rows == 0 and report.status == "complete"
    assert report.stored_rows == 10 and set(read(out)["outcome"]) == {"success"}
    # The holder wrote its name again at its next commit, before the lock went with it.
    assert (out / LOCK_FILE).is_file() and writer_of(out) is None


def test_the_holder_names_itself_again_after_its_lock_file_is_deleted(tmp_path, config) -> None:
    with lock_run(tmp_path):
        open_run(tmp_path, config)
        (tmp_path / LOCK_FILE).unlink()
        assert _try_in_another_process(tmp_path).endswith(
            "(its lock file .lock was deleted, so it is not named); wait for it to finish or "
            "choose another --out"
        )
        write_batch(tmp_path, [{"hypothesis_id": 0, "object": "mug", "gripper": "pg70",
                                "preshape": "default", "context": "table:0",
                                "outcome": "success"}])  # fmt: skip
        assert re.search(
            rf"^refused: .* is being written by process {os.getpid()} \(started ",
            _try_in_another_process(tmp_path),
        )


def test_a_folder_replaced_during_a_run_is_not_written_into(tmp_path: Path, config, make_row):
    out = tmp_path / "db"
    with lock_run(out):
        open_run(out, config)
        write_batch(out, [make_row(0)])
        out.rename(tmp_path / "moved")
        out.mkdir()
        shutil.copy(tmp_path / "moved" / "run.json", out / "run.json")  # a look-alike folder
        expected = re.escape(f"{str(out)!r} is no longer the folder this run locked (it was ")
        with pytest.raises(DatabaseError, match=expected + ".*nothing more is written there"):
            write_batch(out, [make_row(1)])
    assert not (out / "trials").exists()
    assert list(read(tmp_path / "moved")["hypothesis_id"]) == [0]


def test_a_run_refused_before_it_writes_leaves_no_folder_behind(tmp_path: Path, config) -> None:
    out = tmp_path / "a" / "b" / "db"
    plan = {"objects": ["__HIVE_DEFAULT_PARTITION__"], "gripper": "pg70", "preshapes": ["c0"],
            "contexts": ["table:0"], "hypotheses": 1, "hypothesis_ids": None}  # fmt: skip
    expected = re.escape(
        "object name '__HIVE_DEFAULT_PARTITION__' cannot be a partition value (hive's marker of "
        "a missing value: it would read back as null); expected a non-empty name, not "
        "__HIVE_DEFAULT_PARTITION__"
    )
    with pytest.raises(DatabaseError, match=expected):
        with lock_run(out):
            open_run(out, config, plan=plan)
    assert not (tmp_path / "a").exists()
    # Nor does open_run alone write anything before it refuses.
    with pytest.raises(DatabaseError, match="context name '' cannot be a partition value"):
        open_run(out, config, plan={**plan, "objects": ["mug"], "contexts": [""]})
    assert not (tmp_path / "a").exists()
    # A folder that was there already stays.
    out.mkdir(parents=True)
    with pytest.raises(DatabaseError, match="__HIVE_DEFAULT_PARTITION__"):
        with lock_run(out):
            open_run(out, config, plan=plan)
    assert out.is_dir() and list(out.iterdir()) == [out / LOCK_FILE]


def test_a_second_simulate_after_rm_lock_is_refused_and_stores_nothing(tmp_path, capsys) -> None:
    # The case, with the real command: `rm OUT/.lock` during a run, then a second run.
    from grasplens.cli import main

    out = tmp_path / "db"
    argv = ["simulate", "box:0.05x0.05x0.05", "--context", "free_float", "--hypotheses",
            "400000", "--workers", "1", "--no-progress", "--out", str(out)]  # fmt: skip
    env = {**os.environ, "MUJOCO_GL": "egl"}
    quiet = subprocess.DEVNULL
    first = subprocess.Popen(
        [sys.executable, "-m", "grasplens.cli", *argv], env=env, stdout=quiet, stderr=quiet
    )
    try:
        deadline = time.monotonic() + 60
        while not list((out / "trials").rglob("part-*.parquet")):  # it has committed rows
            assert first.poll() is None and time.monotonic() < deadline, "the run did not start"
            time.sleep(0.05)
        (out / LOCK_FILE).unlink()
        capsys.readouterr()
        assert main(argv) == 1
        err = capsys.readouterr().err
        assert err.splitlines() == [
            f"error: {str(out)!r} is being written by another process (its lock file .lock was "
            "deleted, so it is not named); wait for it to finish or choose another --out"
        ]
    finally:
        first.send_signal(signal.SIGTERM)  # ends as Ctrl-C does: what it finished is written
        first.wait(timeout=60)
    report = verify(out)
    assert report.duplicate_rows == 0 and report.stored_rows > 0
    assert report.status == "unfinished" and report.lost_files == report.foreign_files == ()


def test_a_lock_file_nested_thousands_deep_names_no_holder_and_no_traceback(tmp_path) -> None:
    with lock_run(tmp_path):
        (tmp_path / LOCK_FILE).write_text("[" * 100_000)  # not a lock file a run wrote
        assert writer_of(tmp_path) == LockInfo(None, None, None)
        assert _try_in_another_process(tmp_path) == (
            f"refused: {str(tmp_path)!r} is being written by another process (it has not "
            "recorded its id yet); wait for it to finish or choose another --out"
        )

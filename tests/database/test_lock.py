"""The write lock of an output folder: one writer at a time, across real processes and kills."""

from __future__ import annotations

import multiprocessing as mp
import os
import re
import signal
import socket
import subprocess
import sys
import textwrap
import threading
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

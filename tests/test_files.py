"""Atomic file writes and the cache folder (grasplens._files): old file or new, never half."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from grasplens._files import (
    CACHE_ENV_VAR,
    TEMP_PREFIX,
    atomic_writer,
    cache_directory,
    write_atomic,
)


def test_write_atomic_replaces_the_file_and_leaves_nothing_beside_it(tmp_path: Path) -> None:
    target = tmp_path / "run.json"
    target.write_bytes(b"old")
    assert write_atomic(target, "né\n") == target
    assert target.read_bytes() == "né\n".encode()
    assert write_atomic(tmp_path / "new.bin", b"\x00\x01") == tmp_path / "new.bin"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["new.bin", "run.json"]


@pytest.mark.skipif(not hasattr(signal, "SIGKILL"), reason="needs SIGKILL")
def test_a_process_killed_mid_write_leaves_the_old_file(tmp_path: Path) -> None:
    target = tmp_path / "model.skops"
    target.write_bytes(b"old content")
    child = textwrap.dedent(
        f"""
        import os, signal
        from grasplens._files import atomic_writer
        with atomic_writer({str(target)!r}) as handle:
            handle.write(b"new content, " * 10_000)
            handle.flush()
            os.kill(os.getpid(), signal.SIGKILL)
        """
    )
    done = subprocess.run([sys.executable, "-c", child], capture_output=True, timeout=120)
    assert done.returncode == -signal.SIGKILL, done.stderr.decode()
    assert target.read_bytes() == b"old content"
    # What the killed writer left is hidden beside the target, never under the target's name.
    left = [p.name for p in tmp_path.iterdir() if p != target]
    assert len(left) == 1 and left[0].startswith(TEMP_PREFIX) and left[0].endswith(target.name)


def test_a_write_that_raises_removes_its_temp_file_and_keeps_the_old_file(tmp_path: Path) -> None:
    target = tmp_path / "table.json"
    target.write_bytes(b"old")
    with pytest.raises(RuntimeError, match="serialiser failed"):
        with atomic_writer(target) as handle:
            handle.write(b"half of the new")
            raise RuntimeError("serialiser failed")
    assert target.read_bytes() == b"old"
    assert [p.name for p in tmp_path.iterdir()] == ["table.json"]


def test_a_rename_that_fails_removes_its_temp_file(tmp_path: Path) -> None:
    target = tmp_path / "report.html"
    target.mkdir()
    (target / "inside").write_bytes(b"")  # a non-empty folder cannot be replaced by a file
    with pytest.raises(OSError):
        write_atomic(target, "<html>")
    assert [p.name for p in tmp_path.iterdir()] == ["report.html"]


def test_a_missing_folder_is_an_os_error_and_creates_nothing(tmp_path: Path) -> None:
    with pytest.raises(FileNotFoundError):
        write_atomic(tmp_path / "missing" / "x.png", b"png")
    assert list(tmp_path.iterdir()) == []


def test_the_prefix_names_the_temp_file(tmp_path: Path) -> None:
    with atomic_writer(tmp_path / "part.parquet", prefix=".partial-") as handle:
        names = [p.name for p in tmp_path.iterdir()]
        handle.write(b"x")
    assert len(names) == 1 and names[0].startswith(".partial-")
    assert [p.name for p in tmp_path.iterdir()] == ["part.parquet"]


def test_the_cache_folder_honours_the_environment(tmp_path: Path, monkeypatch) -> None:
    monkeypatch.setenv(CACHE_ENV_VAR, str(tmp_path / "env"))
    assert cache_directory() == tmp_path / "env"
    assert cache_directory(tmp_path / "given") == tmp_path / "given"  # an explicit folder wins


def test_the_cache_folder_defaults_to_the_home_cache(monkeypatch, tmp_path: Path) -> None:
    monkeypatch.setenv("HOME", str(tmp_path))
    monkeypatch.setenv(CACHE_ENV_VAR, "")  # empty counts as unset
    assert cache_directory() == tmp_path / ".cache" / "grasplens" / "convex"
    monkeypatch.delenv(CACHE_ENV_VAR)
    assert cache_directory() == tmp_path / ".cache" / "grasplens" / "convex"
    assert cache_directory("~/elsewhere") == tmp_path / "elsewhere"
    monkeypatch.setenv(CACHE_ENV_VAR, "~/from-env")
    assert cache_directory() == Path(os.path.expanduser("~/from-env"))

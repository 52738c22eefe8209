"""Shared fixtures for the objects tests: where the YCB test meshes live."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import pytest

YCB_DIR = Path(__file__).resolve().parents[2] / ".." / "shared" / "data" / "ycb"


@pytest.fixture(scope="session")
def ycb_path() -> Callable[[str], Path]:
    """A function: YCB object name → its visual mesh path; skips when shared data is absent."""

    def find(name: str) -> Path:
        path = YCB_DIR.resolve() / name / "textured_simple_reoriented.obj"
        if not path.is_file():
            pytest.skip(f"YCB test mesh {path} not found (shared/data/ycb is outside the repo)")
        return path

    return find


@pytest.fixture(scope="session")
def ycb_urdf() -> Callable[[str], Path]:
    """A function: YCB object name → its model.urdf path; skips when shared data is absent."""

    def find(name: str) -> Path:
        path = YCB_DIR.resolve() / name / "model.urdf"
        if not path.is_file():
            pytest.skip(f"YCB test URDF {path} not found (shared/data/ycb is outside the repo)")
        return path

    return find

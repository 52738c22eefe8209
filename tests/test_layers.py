"""The package's layers and its import circles, as pyproject.toml's import-linter contracts say.

``make test`` enforces what ``make lint`` checks: a module importing from a layer above its own
(learn writing PNGs through report), or two modules of one package importing each other through
a circle (objects.decomposition -> model -> stable_poses), fails here with lint-imports' report;
so does a new top-level module that has no layer yet (the contract is exhaustive).
"""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _lint_imports() -> str:
    beside = Path(sys.executable).with_name("lint-imports")
    found = str(beside) if beside.is_file() else shutil.which("lint-imports")
    if found is None:
        pytest.skip("import-linter is not installed (pip install -e '.[dev]')")
    return found


def test_every_import_follows_the_layers_and_no_package_has_a_circle() -> None:
    done = subprocess.run(
        [_lint_imports(), "--config", str(ROOT / "pyproject.toml"), "--no-cache", "--no-logo"],
        cwd=ROOT, capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert done.returncode == 0, done.stdout + done.stderr


MAX_MODULE_LINES = 500  # issue "a house that is easy to extend": rooms of a readable size


def test_no_module_of_the_package_is_over_500_lines() -> None:
    sizes = {
        str(path.relative_to(ROOT)): len(path.read_text(encoding="utf-8").splitlines())
        for path in (ROOT / "src" / "grasplens").rglob("*.py")
    }
    too_long = {path: n for path, n in sizes.items() if n > MAX_MODULE_LINES}
    assert not too_long, f"split these by concern (over {MAX_MODULE_LINES} lines): {too_long}"

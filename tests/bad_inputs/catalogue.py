"""The shared check of the bad-input catalogue; see ``tests/bad_inputs/conftest.py``."""

from __future__ import annotations

import io
import os
import shlex
import sys
import tempfile
import warnings
from collections.abc import Iterator
from contextlib import contextmanager, redirect_stderr, redirect_stdout
from dataclasses import dataclass, field
from pathlib import Path

__all__ = [
    "GARBAGE",
    "OUT",
    "UNTOUCHED",
    "Case",
    "Files",
    "Outcome",
    "assert_refused",
    "expand",
    "run_case",
    "small_database",
]

SHARED = Path(__file__).resolve().parents[3] / "shared"
#: A case's files: path under {tmp} -> text (placeholders expanded) or bytes.
Files = dict[str, str | bytes]
#: Bytes no file format of the project reads: every byte value, four times.
GARBAGE = bytes(range(256)) * 4
#: The output option of a case and what must then not exist.
OUT = ("--out", "{tmp}/o")
UNTOUCHED = ("{tmp}/o",)


@dataclass(frozen=True)
class Case:
    """One bad command line.

    argv : the arguments after ``grasplens``; ``{tmp}``, ``{db}`` and ``{shared}`` are replaced.
    names : fragments the error line must contain (case-insensitive), e.g. the bad value.
    untouched : paths (same placeholders) that must not exist afterwards (the OUT folder).
    id : a short name for the test id.
    """

    id: str
    argv: tuple[str, ...]
    names: tuple[str, ...] = ()
    untouched: tuple[str, ...] = ()
    files: Files = field(default_factory=dict)  # relative to {tmp}: content


@dataclass(frozen=True)
class Outcome:
    code: int
    out: str
    err: str


def small_database(folder: Path) -> Path:
    """``{db}``: a finished grasp database of a built-in box, two contexts, 8 hypotheses each
    (a few seconds to simulate); made once per test session by the ``database`` fixture."""
    from grasplens.cli import main

    code = main(["simulate", "box:0.05x0.05x0.05", "--context", "free_float", "--context",
                 "table:0", "--hypotheses", "8", "--workers", "1", "--no-progress",
                 "--out", str(folder)])  # fmt: skip
    assert code == 0, f"could not build the catalogue's database in {folder}"
    return folder


def expand(text: str, tmp: Path, db: Path | None = None) -> str:
    return (
        text.replace("{tmp}", str(tmp))
        .replace("{db}", str(db or ""))
        .replace("{shared}", str(SHARED))
    )


def run_case(case: Case, tmp: Path, db: Path | None = None) -> Outcome:
    """Write the case's files under ``tmp`` and run its command line in this process."""
    from grasplens.cli import main

    for name, content in case.files.items():
        path = tmp / name
        path.parent.mkdir(parents=True, exist_ok=True)
        if isinstance(content, bytes):
            path.write_bytes(content)
        else:
            path.write_text(expand(content, tmp, db))
    argv = [expand(a, tmp, db) for a in case.argv]
    out, err = io.StringIO(), io.StringIO()
    # What a user's terminal would show: warnings printed as a fresh interpreter prints them
    # (pytest would record them instead), and what C libraries write to file descriptor 2.
    with _as_in_a_shell(err), redirect_stdout(out), redirect_stderr(err):
        try:
            code = main(argv)
        except SystemExit as exc:  # a command must return, but count it as an exit
            code = exc.code if isinstance(exc.code, int) else 1
        except BaseException as exc:  # a traceback reaching the user
            return Outcome(-1, out.getvalue(), f"{type(exc).__name__}: {exc}")
    return Outcome(code, out.getvalue(), err.getvalue())


@contextmanager
def _as_in_a_shell(err: io.StringIO) -> Iterator[None]:
    """Python's default warning filters, warnings shown on (the redirected) ``sys.stderr``, and
    what is written to file descriptor 2 added to ``err`` when the block ends."""
    saved = os.dup(2)
    with tempfile.TemporaryFile() as c_err, warnings.catch_warnings():
        warnings.resetwarnings()
        for category in (DeprecationWarning, PendingDeprecationWarning, ImportWarning,
                         ResourceWarning):  # fmt: skip
            warnings.simplefilter("ignore", category)

        def show(message, category, filename, lineno, file=None, line=None):  # noqa: ANN001
            sys.stderr.write(warnings.formatwarning(message, category, filename, lineno, line))

        warnings.showwarning = show
        sys.stderr.flush()
        os.dup2(c_err.fileno(), 2)
        try:
            yield
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            c_err.seek(0)
            err.write(c_err.read().decode(errors="replace"))


def problems(case: Case, outcome: Outcome, tmp: Path, db: Path | None = None) -> list[str]:
    """What is wrong with how the CLI answered a bad input (empty when it was handled)."""
    found = []
    lines = [line for line in outcome.err.strip().splitlines() if line.strip()]
    if outcome.code == 0:
        found.append("exit status 0")
    if outcome.code == -1:
        found.append(f"raised {outcome.err}")
    if len(lines) != 1:
        found.append(f"{len(lines)} lines on stderr: {outcome.err!r}")
    elif not lines[0].startswith("error: "):
        found.append(f"not an 'error: ' line: {lines[0]!r}")
    text = outcome.err.lower()
    for name in case.names:
        if expand(name, tmp, db).lower() not in text:
            found.append(f"error does not name {name!r}: {outcome.err.strip()!r}")
    if "traceback" in text:
        found.append("a traceback")
    for path in case.untouched:
        if Path(expand(path, tmp, db)).exists():
            found.append(f"{path} was written")
    return found


def assert_refused(case: Case, tmp: Path, db: Path | None = None) -> None:
    """Run ``case`` and fail with every way its answer falls short."""
    os.environ.setdefault("MUJOCO_GL", "egl")
    outcome = run_case(case, tmp, db)
    found = problems(case, outcome, tmp, db)
    assert not found, f"grasplens {shlex.join(case.argv)}: " + "; ".join(found)

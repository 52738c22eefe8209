"""Bad inputs of the CLI's entry (the harness's own check): an unknown command and option."""

from __future__ import annotations

import pytest

from tests.bad_inputs.catalogue import Case, assert_refused

CASES = [
    Case("unknown-command", ("nosuch",), names=("nosuch",)),
    Case(
        "unknown-option",
        ("simulate", "mug", "--nosuch", "--out", "{tmp}/o"),
        names=("--nosuch",),
        untouched=("{tmp}/o",),
    ),  # fmt: skip
]


@pytest.mark.parametrize("case", CASES, ids=[c.id for c in CASES])
def test_refused(case, tmp_path):
    assert_refused(case, tmp_path)


def test_a_case_runs_against_the_shared_small_database(tmp_path, database):
    case = Case("db-unknown-source", ("transfer", "{db}", "--source", "nosuch"),
                names=("nosuch",))  # fmt: skip
    assert_refused(case, tmp_path, database)


def test_the_harness_sees_warnings_and_what_c_code_writes_to_stderr():
    """A case is judged on what a terminal would show: a warning pytest would otherwise record,
    and bytes written to file descriptor 2 (as OpenCV's own messages are), count as lines."""
    import io
    import os
    import warnings
    from contextlib import redirect_stderr

    from tests.bad_inputs.catalogue import _as_in_a_shell

    err = io.StringIO()
    with _as_in_a_shell(err), redirect_stderr(err):
        warnings.warn("a warning line", UserWarning, stacklevel=1)
        os.write(2, b"from C\n")
    text = err.getvalue()
    assert "a warning line" in text and text.endswith("from C\n")

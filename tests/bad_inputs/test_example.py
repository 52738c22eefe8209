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


def test_a_database_case_is_refused_with_the_database_untouched(tmp_path, database):
    case = Case("db-unknown-source", ("transfer", "{db}", "--source", "nosuch"),
                names=("nosuch",))  # fmt: skip
    assert_refused(case, tmp_path, database)

"""The bad-input catalogue (issue 22): every case is a command line a user might type with one
wrong value, and each must end in one clean line before any work.

A case is a :class:`tests.bad_inputs.catalogue.Case`: the argument list (``{tmp}`` stands for
the test's scratch folder, ``{db}`` for a small finished database, ``{shared}`` for ../shared),
fragments the error line must contain (the value or key it names), and the output paths that
must not be created. :func:`~tests.bad_inputs.catalogue.assert_refused` runs the real CLI
in-process (``grasplens.cli.main``) and asserts a non-zero exit, exactly one line on stderr,
spelled ``error: ...``, naming the fragments, no traceback, and nothing written at those paths.
Each module here holds a list ``CASES`` and one parametrized test over it;
``bench/bad_inputs.py`` runs every module's cases and prints how many were handled.
"""

from __future__ import annotations

import pytest

from tests.bad_inputs.catalogue import small_database


@pytest.fixture(scope="session")
def database(tmp_path_factory):
    """The ``{db}`` of the cases: ``assert_refused(case, tmp_path, database)``."""
    return small_database(tmp_path_factory.mktemp("catalogue") / "db")

"""Bad inputs of ``grasplens robustness`` and ``grasplens export`` on a small finished database
({db}): each is refused in one ``error:`` line naming the value, before the neighbourhood
database or the export folder is created."""

from __future__ import annotations

import pytest

from tests.bad_inputs.catalogue import Case, assert_refused

NB = "{tmp}/nb"
EXPORTED = "{tmp}/x"


def rob(id: str, *args: str, names: tuple[str, ...] = (), files: dict | None = None) -> Case:
    """A ``robustness {db}`` case writing to {tmp}/nb, which must not be created."""
    argv = ("robustness", "{db}", *args, "--workers", "1", "--no-progress", "--out", NB)
    return Case(id, argv, names=names, untouched=(NB,), files=files or {})


def parent(id: str, *args: str, names: tuple[str, ...] = ()) -> Case:
    """A ``robustness {db} --ids 1`` case with one more bad option."""
    return rob(id, "--ids", "1", *args, names=names)


def export(id: str, *args: str, db: str = "{db}", names: tuple[str, ...] = (),
           files: dict | None = None) -> Case:  # fmt: skip
    argv = ("export", db, *args, "--no-progress", "--out", EXPORTED)
    return Case(id, argv, names=names, untouched=(EXPORTED,), files=files or {})


CASES = [
    # ------------------------------------------------------------------------------ parents
    rob("ids-not-stored", "--ids", "99999999", names=("99999999", "does not hold")),
    rob("ids-one-not-stored", "--ids", "1,2,5000", names=("5000", "does not hold")),
    rob("ids-negative", "--ids", "-1", names=("-1",)),
    rob("ids-text", "--ids", "1,x", names=("1,x",)),
    rob("ids-empty", "--ids", "", names=("--ids",)),
    rob("ids-float", "--ids", "1.5", names=("1.5",)),
    rob("ids-huge", "--ids", "1e30", names=("1e30",)),
    rob("ids-repeated", "--ids", "1,1", names=("[1, 1]",)),
    rob("ids-and-successes", "--ids", "1", "--successes", "2", names=("--ids", "--successes")),
    rob("neither-ids-nor-successes", names=("--ids", "--successes")),
    rob("successes-zero", "--successes", "0", names=("0",)),
    rob("successes-negative", "--successes", "-3", names=("-3",)),
    rob("successes-text", "--successes", "all", names=("all",)),
    rob("context-unknown", "--successes", "2", "--context", "nosuch", names=("nosuch",)),
    rob("context-of-another-run", "--successes", "2", "--context", "table:5",
        names=("table:5",)),
    # --------------------------------------------------------------------------- neighbours
    parent("neighbours-zero", "--neighbours", "0", names=("0",)),
    parent("neighbours-negative", "--neighbours", "-4", names=("-4",)),
    parent("neighbours-huge", "--neighbours", "10001", names=("10001",)),
    parent("neighbours-text", "--neighbours", "ten", names=("ten",)),
    parent("translation-negative", "--translation", "-0.001", names=("-0.001",)),
    parent("translation-nan", "--translation", "nan", names=("nan",)),
    parent("translation-inf", "--translation", "inf", names=("inf",)),
    parent("translation-huge", "--translation", "1", names=("1.0", "0.1")),
    parent("translation-1e300", "--translation", "1e300", names=("1e+300",)),
    parent("rotation-negative", "--rotation", "-0.1", names=("-0.1",)),
    parent("rotation-nan", "--rotation", "nan", names=("nan",)),
    parent("rotation-huge", "--rotation", "4", names=("4.0", "3.142")),
    parent("source-unknown", "--source", "nosuch", names=("nosuch",)),
    Case("workers-zero", ("robustness", "{db}", "--ids", "1", "--workers", "0", "--out", NB),
         names=("0",), untouched=(NB,)),
    # ------------------------------------------------------------------------------ folders
    Case("db-missing", ("robustness", "{tmp}/none", "--ids", "1", "--out", NB),
         names=("none",), untouched=(NB,)),
    Case("db-empty-folder", ("robustness", "{tmp}/empty", "--ids", "1", "--out", NB),
         names=("empty",), untouched=(NB,), files={"empty/.keep": ""}),
    Case("db-is-a-file", ("robustness", "{tmp}/file", "--ids", "1", "--out", NB),
         names=("file",), untouched=(NB,), files={"file": "x"}),
    Case("db-garbage-run-json", ("robustness", "{tmp}/bad", "--ids", "1", "--out", NB),
         names=("run.json",), untouched=(NB,), files={"bad/run.json": "{not json"}),
    Case("out-is-the-db", ("robustness", "{db}", "--ids", "1", "--out", "{db}"),
         names=("OUT itself",)),
    Case("out-is-a-file", ("robustness", "{db}", "--ids", "1", "--out", "{tmp}/file"),
         names=("file",), files={"file": "x"}),
    # ------------------------------------------------------------------------------- export
    export("export-context-unknown", "--context", "nosuch", names=("nosuch",)),
    export("export-context-not-simulated", "--context", "table:1", names=("table:1",)),
    export("export-context-missing", names=("--context",)),
    export("export-format-unknown", "--context", "free_float", "--format", "npz",
           names=("npz",)),
    export("export-collisions-unknown", "--context", "free_float", "--collisions", "drop",
           names=("drop",)),
    export("export-db-missing", "--context", "free_float", db="{tmp}/none", names=("none",)),
    export("export-db-empty-folder", "--context", "free_float", db="{tmp}/empty",
           names=("empty",), files={"empty/.keep": ""}),
    export("export-db-is-a-file", "--context", "free_float", db="{tmp}/file",
           names=("file",), files={"file": "x"}),
    export("export-db-garbage-run-json", "--context", "free_float", db="{tmp}/bad",
           names=("run.json",), files={"bad/run.json": "[1, 2"}),
    Case("export-out-is-a-file",
         ("export", "{db}", "--context", "free_float", "--no-progress", "--out", "{tmp}/file"),
         names=("file", "is a file"), files={"file": "x"}),
    Case("export-out-below-a-file",
         ("export", "{db}", "--context", "free_float", "--no-progress", "--out",
          "{tmp}/file/sub"), names=("file/sub",), files={"file": "x"}),
]  # fmt: skip


# The catalogue's {db} (tests/bad_inputs/conftest.py), as bench/bad_inputs.py runs these cases.
@pytest.mark.parametrize("case", CASES, ids=[c.id for c in CASES])
def test_refused(case, tmp_path, database):
    assert_refused(case, tmp_path, database)

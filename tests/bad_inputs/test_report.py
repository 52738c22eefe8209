"""Bad inputs of ``report``, ``reproduce`` and ``transfer``: each is one ``error:`` line naming the
bad value, and no output folder is made (see tests/bad_inputs/conftest.py)."""

from __future__ import annotations

from collections.abc import Callable

import pytest

from tests.bad_inputs.catalogue import GARBAGE, OUT, UNTOUCHED, Case, Files, assert_refused

_RUN = "run.json"


def _report(id: str, *argv: str, names: tuple[str, ...] = (), files: Files | None = None) -> Case:
    return Case(f"report-{id}", ("report", *argv), names=names, untouched=UNTOUCHED,
                files=files or {})  # fmt: skip


def _reproduce(
    id: str, *argv: str, names: tuple[str, ...] = (), files: Files | None = None
) -> Case:
    full = ("reproduce", *argv)
    if "--out" not in argv:
        full += OUT
    return Case(f"reproduce-{id}", full, names=names, untouched=UNTOUCHED, files=files or {})


def _transfer(id: str, *argv: str, names: tuple[str, ...] = (), files: Files | None = None) -> Case:
    return Case(f"transfer-{id}", ("transfer", *argv), names=names, files=files or {})


def _database_cases(make: Callable[..., Case], *argv: str) -> list[Case]:
    """The bad database arguments ``report`` and ``transfer`` both refuse (``make``: one of
    the case makers above; ``argv`` after the database)."""
    return [
        make("missing-database", "{tmp}/nosuch", *argv, names=("{tmp}/nosuch",)),
        make("file-as-database", "{tmp}/afile", *argv, names=("afile",),
             files={"afile": "not a folder"}),
        make("folder-not-a-database", "{tmp}/empty", *argv, names=("empty",),
             files={"empty/readme": "no run.json here"}),
        make("garbage-run-json", "{tmp}/db1", *argv, names=(_RUN,),
             files={"db1/run.json": GARBAGE}),
    ]  # fmt: skip


CUP = ("--object", "cup=mug")

#: Cases that need no database.
NO_DATABASE_CASES = [
    # report: the databases
    *_database_cases(_report, *OUT),
    _report("empty-run-json", "{tmp}/db0", *OUT, names=(_RUN,), files={"db0/run.json": ""}),
    _report(
        "run-json-not-an-object",
        "{tmp}/db2",
        *OUT,
        names=(_RUN,),
        files={"db2/run.json": "[1, 2]"},
    ),
    _report("run-json-a-folder", "{tmp}/db3", *OUT, names=(_RUN,), files={"db3/run.json/x": "x"}),
    _report("no-database", *OUT, names=("DATABASE",)),
    # report: the options
    _report("unknown-option", "{tmp}/nosuch", "--colour", *OUT, names=("--colour",)),
    _report(
        "progress-with-a-value", "{tmp}/nosuch", "--progress=yes", *OUT, names=("--progress",)
    ),  # fmt: skip
    _report("out-missing-value", "{tmp}/nosuch", "--out", names=("--out",)),
    _report("title-missing-value", "{tmp}/nosuch", "--title", names=("--title",)),
    # reproduce: the paper
    _reproduce("unknown-paper", "nosuch", *CUP, names=("nosuch", "context-transfer")),
    _reproduce(
        "paper-without-reproduction", "power-grasp", *CUP, names=("power-grasp", "context-transfer")
    ),  # fmt: skip
    _reproduce(
        "soft-gripper-paper",
        "Soft-gripper visual metrics",
        *CUP,
        names=("soft-gripper visual metrics",),
    ),  # fmt: skip
    _reproduce("empty-paper-name", "", *CUP, names=("''", "context-transfer")),
    _reproduce("seed-number-as-paper", "001", *CUP, names=("'001'",)),
    _reproduce("no-paper", names=("PAPER",)),
    # the old internal id: its note waits for the checks, so a refusal is one line
    _reproduce("old-id-bad-object", "seed001", "--object", "cup=nosuch", names=("nosuch",)),
    _reproduce(
        "old-id-mass-of-no-object", "seed001", *CUP, "--mass", "corny=0.4", names=("corny",)
    ),
    # reproduce: the objects
    _reproduce("no-object", "context-transfer", names=("--object",)),
    _reproduce("object-without-spec", "context-transfer", "--object", "cup", names=("'cup'",)),
    _reproduce("object-without-name", "context-transfer", "--object", "=mug", names=("'=mug'",)),
    _reproduce("object-empty-spec", "context-transfer", "--object", "cup=", names=("'cup='",)),
    _reproduce(
        "object-not-the-papers",
        "context-transfer",
        "--object",
        "plate=mug",
        names=("plate", "corny"),
    ),  # fmt: skip
    _reproduce(
        "object-unknown-builtin", "context-transfer", "--object", "cup=nosuch", names=("nosuch",)
    ),  # fmt: skip
    _reproduce(
        "object-missing-mesh",
        "context-transfer",
        "--object",
        "cup={tmp}/no.obj",
        names=("{tmp}/no.obj",),
    ),  # fmt: skip
    _reproduce(
        "object-empty-mesh",
        "context-transfer",
        "--object",
        "cup={tmp}/empty.obj",
        names=("empty.obj",),
        files={"empty.obj": ""},
    ),  # fmt: skip
    _reproduce(
        "object-garbage-mesh",
        "context-transfer",
        "--object",
        "cup={tmp}/bad.stl",
        names=("bad.stl",),
        files={"bad.stl": GARBAGE},
    ),  # fmt: skip
    _reproduce(
        "object-given-twice",
        "context-transfer",
        *CUP,
        "--object",
        "cup=box",
        names=("cup", "twice"),
    ),  # fmt: skip
    _reproduce(
        "object-bad-size", "context-transfer", "--object", "cup=box:0x1x1", names=("box:0x1x1",)
    ),  # fmt: skip
    # reproduce: the masses
    _reproduce("mass-negative", "context-transfer", *CUP, "--mass", "cup=-1", names=("cup=-1",)),
    _reproduce("mass-zero", "context-transfer", *CUP, "--mass", "cup=0", names=("cup=0",)),
    _reproduce("mass-nan", "context-transfer", *CUP, "--mass", "cup=nan", names=("cup=nan",)),
    _reproduce("mass-inf", "context-transfer", *CUP, "--mass", "cup=inf", names=("cup=inf",)),
    _reproduce(
        "mass-text", "context-transfer", *CUP, "--mass", "cup=heavy", names=("cup=heavy",)
    ),  # fmt: skip
    _reproduce("mass-without-name", "context-transfer", *CUP, "--mass", "0.3", names=("'0.3'",)),
    _reproduce(
        "mass-of-no-object", "context-transfer", *CUP, "--mass", "corny=0.4", names=("corny",)
    ),  # fmt: skip
    # reproduce: the numbers
    _reproduce(
        "hypotheses-zero",
        "context-transfer",
        *CUP,
        "--hypotheses",
        "0",
        names=("--hypotheses", "0"),
    ),  # fmt: skip
    _reproduce(
        "hypotheses-negative",
        "context-transfer",
        *CUP,
        "--hypotheses",
        "-5",
        names=("--hypotheses", "-5"),
    ),  # fmt: skip
    _reproduce(
        "hypotheses-huge",
        "context-transfer",
        *CUP,
        "--hypotheses",
        "10000000000",
        names=("--hypotheses", "10000000000"),
    ),  # fmt: skip
    _reproduce(
        "hypotheses-text",
        "context-transfer",
        *CUP,
        "--hypotheses",
        "many",
        names=("--hypotheses", "many"),
    ),  # fmt: skip
    _reproduce(
        "hypotheses-float",
        "context-transfer",
        *CUP,
        "--hypotheses",
        "2.5",
        names=("--hypotheses", "2.5"),
    ),  # fmt: skip
    _reproduce(
        "seed-negative", "context-transfer", *CUP, "--seed", "-1", names=("--seed", "-1")
    ),  # fmt: skip
    _reproduce(
        "seed-huge", "context-transfer", *CUP, "--seed", str(2**63), names=("--seed", str(2**63))
    ),  # fmt: skip
    _reproduce(
        "workers-zero", "context-transfer", *CUP, "--workers", "0", names=("--workers", "0")
    ),  # fmt: skip
    _reproduce(
        "out-is-a-file",
        "context-transfer",
        *CUP,
        "--out",
        "{tmp}/afile",
        names=("afile",),
        files={"afile": "x"},
    ),  # fmt: skip
    _reproduce(
        "unknown-option", "context-transfer", *CUP, "--preshape", "c0", names=("--preshape",)
    ),  # fmt: skip
    # transfer: the databases
    *_database_cases(_transfer),
    _transfer("no-database", names=("OUT",)),
    _transfer("unknown-option", "{tmp}/nosuch", "--html", names=("--html",)),
]

#: Cases on the catalogue's small finished database ``{db}`` (contexts free_float, table:0).
DATABASE_CASES = [
    _report(
        "out-is-a-file", "{db}", "--out", "{tmp}/afile", names=("afile",), files={"afile": "x"}
    ),
    _report("html-is-a-folder", "{db}", "--html", "{tmp}", names=("--html",)),
    _report("html-and-out", "{db}", "--html", "{tmp}/r.html", *OUT, names=("--html", "--out")),
    _report(
        "unknown-source", "{db}", "--source", "table:9", *OUT, names=("table:9", "free_float")
    ),  # fmt: skip
    _report("source-misspelt", "{db}", "--source", "freefloat", *OUT, names=("freefloat",)),
    _report("database-and-a-missing-one", "{db}", "{tmp}/nosuch", *OUT, names=("nosuch",)),
    _transfer("unknown-source", "{db}", "--source", "table:9", names=("table:9",)),
    _transfer("unknown-target", "{db}", "--target", "shelf:0", names=("shelf:0",)),
    _transfer(
        "metrics-unknown-source", "{db}", "--metrics", "--source", "bin:0", names=("bin:0",)
    ),  # fmt: skip
    _transfer("target-equals-source", "{db}", "--target", "free_float", names=("free_float",)),
]

#: Every case, as bench/bad_inputs.py counts them (it gives {db} to all).
CASES = [*NO_DATABASE_CASES, *DATABASE_CASES]


@pytest.mark.parametrize("case", CASES, ids=[c.id for c in CASES])
def test_refused(case, tmp_path, database):
    assert_refused(case, tmp_path, database)

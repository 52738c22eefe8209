"""Bad inputs of ``grasplens db summary`` and ``grasplens db verify`` (and of a reading command,
``transfer``): folders that are not databases, run.json files that are not a run's, and
databases with a part lost, changed, foreign or damaged, or a ledger gone. Each is refused in
one ``error:`` line naming the folder, file or value, with a non-zero exit.

A case that needs a database works on a copy of the catalogue's small database at ``{tmp}/db``
(never on ``{db}`` itself, which other modules share), damaged first by the function
:data:`DAMAGE` gives for its id.
"""

from __future__ import annotations

import json
import shutil
from collections.abc import Callable
from pathlib import Path

import pyarrow.parquet as pq
import pytest

from tests.bad_inputs.catalogue import Case, assert_refused

DB = "{tmp}/db"
RUN = "db/run.json"  # a run.json the case writes, relative to {tmp}
READERS = ("summary", "verify")


# A sound plan, which a case spoils in one key.
PLAN = {"objects": ["box"], "gripper": "g", "preshapes": ["c0"], "contexts": ["free_float"],
        "hypotheses": 2, "hypothesis_ids": None}  # fmt: skip


def _run_json(**changes: object) -> str:
    doc: dict[str, object] = {"format": "grasplens-run", "format_version": 1, "config": {}}
    doc.update(changes)
    return json.dumps(doc)


def _argv(command: str, *args: str) -> tuple[str, ...]:
    return ("db", command, *args, *(("--no-progress",) if command == "verify" else ()))


def _both(
    name: str, args: tuple[str, ...], names: tuple[str, ...], files: dict | None = None
) -> list[Case]:
    """The case for ``db summary`` and for ``db verify``."""
    return [
        Case(f"{command}-{name}", _argv(command, *args), names=names, files=dict(files or {}))
        for command in READERS
    ]


def _run_json_case(name: str, content: str | bytes, *names: str, **more: str) -> list[Case]:
    files = {RUN: content, **{f"db/{k}": v for k, v in more.items()}}
    return _both(name, (DB,), names, files)


# ------------------------------------------------------------------- folders that are not a db
FOLDERS = [
    *_both("missing-folder", ("{tmp}/nowhere",), ("{tmp}/nowhere",)),
    *_both("a-file", ("{tmp}/afile",), ("{tmp}/afile",), {"afile": "not a folder"}),
    *_both(
        "folder-without-run-json", ("{tmp}/other",), ("{tmp}/other",), {"other/notes.txt": "mine"}
    ),  # fmt: skip
    *_both("run-json-is-a-folder", (DB,), ("{tmp}/db",), {"db/run.json/inside": "x"}),
    *_both("empty-name", ("",), ("no grasp database",)),
]

# ----------------------------------------------------------------- run.json that is not a run's
RUN_JSONS = [
    *_run_json_case("run-json-empty", "", "run.json"),
    *_run_json_case("run-json-garbage", "{{{ not json", "run.json"),
    *_run_json_case("run-json-binary", b"\xff\xfe\x00\x01garbage", "run.json"),
    *_run_json_case("run-json-a-list", "[1, 2, 3]", "run.json", "format='grasplens-run'"),
    *_run_json_case("run-json-a-number", "12", "run.json", "format='grasplens-run'"),
    *_run_json_case("run-json-nested-deep", "[" * 100_000, "run.json", "nested too deeply"),
    *_run_json_case("run-json-other-format", _run_json(format="other"), "run.json", "format"),
    *_run_json_case("run-json-no-config", json.dumps({"format": "grasplens-run"}), "'config'"),
    *_run_json_case("run-json-config-a-list", _run_json(config=[1]), "run.json", "config"),
    *_run_json_case("run-json-config-null", _run_json(config=None), "run.json", "config"),
    *_run_json_case(
        "run-json-of-a-sweep",
        _run_json(config={"kind": "parameter_sweep"}),
        "parameter-sweep folder",
    ),  # fmt: skip
    *_run_json_case("run-json-plan-a-string", _run_json(plan="all"), "run.json", "plan"),
    *_run_json_case(
        "run-json-plan-without-contexts",
        _run_json(plan={k: v for k, v in PLAN.items() if k != "contexts"}),
        "run.json",
        "'contexts'",
    ),
    *_run_json_case(
        "run-json-negative-hypotheses",
        _run_json(plan={**PLAN, "hypotheses": -3}),
        "run.json",
        "'hypotheses' is -3",
    ),
    *_run_json_case(
        "run-json-ids-not-integers",
        _run_json(plan={**PLAN, "hypothesis_ids": ["a", "b"]}),
        "run.json",
        "'hypothesis_ids'",
    ),
    *_run_json_case(
        "run-json-objects-a-string",
        _run_json(plan={**PLAN, "objects": "box"}),
        "run.json",
        "'objects' is 'box'",
    ),
    *_run_json_case("run-json-run-id-a-number", _run_json(run_id=5), "run.json", "run_id is 5"),
    *_run_json_case("run-json-run-id-empty", _run_json(run_id=""), "run.json", "run_id is ''"),
    *_run_json_case(
        "run-json-trials-a-file", _run_json(), "trials", "not a folder", trials="in the way"
    ),  # fmt: skip
]

# ------------------------------------------------------------------------- damaged databases
DAMAGED_IDS = (
    "deleted-part", "changed-part", "foreign-part", "part-without-identity", "stray-file",
    "copied-part", "backup-folder", "truncated-part", "ledger-deleted", "ledger-garbage",
    "ledger-a-folder", "ledger-of-another-run", "ledger-negative-rows", "ledger-names-a-ghost",
    "stray-folder", "ledger-nested-deep",
)  # fmt: skip
DAMAGED_NAMES = {
    "deleted-part": ("lost", "part-0-", "restore"),
    "changed-part": ("lost", "part-0-", "changed"),
    "foreign-part": ("foreign", "part-0-elsewhere.parquet", "move them out of trials/"),
    "part-without-identity": ("foreign", "no run identity"),
    "stray-file": ("notes.txt",),
    "copied-part": ("part-0-copy0000.parquet",),
    "backup-folder": ("outside the plan", "object=box.bak"),
    "truncated-part": ("part-9-trunc000.parquet",),
    "ledger-deleted": ("ledger.jsonl is missing",),
    "ledger-garbage": ("ledger.jsonl line 3", "{this is not json}"),
    "ledger-a-folder": ("ledger.jsonl cannot be read",),
    "ledger-of-another-run": ("ledger.jsonl line 1", "not a ledger entry of this run"),
    "ledger-negative-rows": ("ledger.jsonl line 3",),
    "ledger-names-a-ghost": ("lost", "part-7-ghost000.parquet"),
    "stray-folder": ("trials/junk/part-0-aaaaaaaa.parquet",),
    "ledger-nested-deep": ("ledger.jsonl line 3", "not a ledger entry of this run"),
}
DAMAGED = [
    Case(f"{command}-{damage}", _argv(command, DB), names=("{tmp}/db", *DAMAGED_NAMES[damage]))
    for damage in DAMAGED_IDS
    for command in READERS
] + [
    Case(
        f"transfer-{damage}",
        ("transfer", DB, "--source", "free_float"),
        names=("{tmp}/db", *DAMAGED_NAMES[damage]),
    )  # fmt: skip
    for damage in ("deleted-part", "changed-part", "foreign-part", "ledger-garbage")
]

# -------------------------------------------------------------------------- the command line
USAGE = [
    Case("db-unknown-subcommand", ("db", "nosuch"), names=("nosuch",)),
    Case("summary-without-folder", ("db", "summary"), names=("OUT",)),
    Case("verify-without-folder", ("db", "verify"), names=("OUT",)),
    Case("summary-unknown-option", ("db", "summary", "{db}", "--nosuch"), names=("--nosuch",)),
    Case("verify-unknown-option", ("db", "verify", "{db}", "--nosuch"), names=("--nosuch",)),
    Case("verify-extra-argument", ("db", "verify", "{db}", "{db}"), names=("{db}",)),
    Case("summary-extra-argument", ("db", "summary", "{db}", "more"), names=("more",)),
    Case("verify-json-with-a-value", ("db", "verify", "{db}", "--json=yes"), names=("--json",)),
]

CASES = FOLDERS + RUN_JSONS + DAMAGED + USAGE


# ---------------------------------------------------------------------------------- damages
def _parts(db: Path) -> list[Path]:
    return sorted((db / "trials").rglob("part-*.parquet"))


def _foreign(db: Path) -> None:
    other = db.parent / "other"
    shutil.copytree(db, other)
    doc = json.loads((other / "run.json").read_text())
    doc["run_id"] = "0" * 32  # a second run of the same plan
    (other / "run.json").write_text(json.dumps(doc))
    table = pq.read_table(_parts(db)[0])
    metadata = {**(table.schema.metadata or {}), b"grasplens.run_id": doc["run_id"].encode()}
    pq.write_table(table.replace_schema_metadata(metadata),
                   _parts(db)[0].with_name("part-0-elsewhere.parquet"))  # fmt: skip


def _without_identity(db: Path) -> None:
    table = pq.read_table(_parts(db)[0]).replace_schema_metadata(None)
    pq.write_table(table, _parts(db)[0].with_name("part-0-noone000.parquet"))


def _ledger_line(db: Path, line: bytes) -> None:
    with open(db / "ledger.jsonl", "ab") as handle:
        handle.write(line)


def _ledger_of_another_run(db: Path) -> None:
    text = (db / "ledger.jsonl").read_text()
    run_id = json.loads((db / "run.json").read_text())["run_id"]
    (db / "ledger.jsonl").write_text(text.replace(run_id, "f" * 32))


def _ledger_entry(db: Path, **entry: object) -> None:
    run_id = json.loads((db / "run.json").read_text())["run_id"]
    part = "trials/object=box/gripper=parallel_jaw/context=free_float/part-7-ghost000.parquet"
    line = {"part": part, "rows": 8, "bytes": 100, "sha256": "0" * 64, "run": run_id, **entry}
    _ledger_line(db, (json.dumps(line) + "\n").encode())


def _stray_folder(db: Path) -> None:
    (db / "trials" / "junk").mkdir()
    shutil.copy(_parts(db)[0], db / "trials" / "junk" / "part-0-aaaaaaaa.parquet")


def _ledger_folder(db: Path) -> None:
    (db / "ledger.jsonl").unlink()
    (db / "ledger.jsonl").mkdir()


DAMAGE: dict[str, Callable[[Path], None]] = {
    "deleted-part": lambda db: _parts(db)[0].unlink(),
    "changed-part": lambda db: _parts(db)[0].write_bytes(_parts(db)[0].read_bytes() + b"\0"),
    "foreign-part": _foreign,
    "part-without-identity": _without_identity,
    "stray-file": lambda db: (db / "trials" / "notes.txt").write_text("my notes"),
    "copied-part": lambda db: shutil.copy(_parts(db)[0],
                                          _parts(db)[0].with_name("part-0-copy0000.parquet")),
    "backup-folder": lambda db: shutil.copytree(db / "trials" / "object=box",
                                                db / "trials" / "object=box.bak"),
    "truncated-part": lambda db: _parts(db)[0].with_name("part-9-trunc000.parquet").write_bytes(
        _parts(db)[0].read_bytes()[:100]
    ),
    "ledger-deleted": lambda db: (db / "ledger.jsonl").unlink(),
    "ledger-garbage": lambda db: _ledger_line(db, b"{this is not json}\n"),
    "ledger-a-folder": _ledger_folder,
    "ledger-negative-rows": lambda db: _ledger_entry(db, rows=-1),
    "ledger-names-a-ghost": _ledger_entry,
    "stray-folder": _stray_folder,
    "ledger-nested-deep": lambda db: _ledger_line(db, b"[" * 50_000 + b"\n"),
    "ledger-of-another-run": _ledger_of_another_run,
}  # fmt: skip


@pytest.mark.parametrize("case", CASES, ids=[c.id for c in CASES])
def test_refused(case, tmp_path, database):
    damage = next((d for d in DAMAGE if case.id.endswith(f"-{d}")), None)
    if damage is not None:
        shutil.copytree(database, tmp_path / "db")
        DAMAGE[damage](tmp_path / "db")
    assert_refused(case, tmp_path, database)


def test_every_damage_is_a_case_for_both_commands() -> None:
    ids = {c.id for c in CASES}
    assert set(DAMAGE) == set(DAMAGED_IDS) == set(DAMAGED_NAMES)
    assert all(f"{command}-{d}" in ids for d in DAMAGE for command in READERS)
    assert len(CASES) >= 80

"""What a resume settles before it writes: the ledger against the part files on disk.

:func:`settle` runs under the run's lock when :func:`grasplens.database.open_run` reopens a
folder whose run has an identity (see :mod:`grasplens.database.ledger`). It cuts a torn last
ledger line; ledgers the parts this run wrote but a kill kept from the ledger, after checking
them (this run's identity, readable, no trial they hold stored in another file); records the
committed parts that are gone (``"forget"``), so the resume simulates their trials again, and
says so; and refuses to go on when a committed part changed size, when a part is not this run's,
or when the ledger itself is damaged, naming the file and the fix. It never deletes or moves a
user's file. Verifying without changing anything is :mod:`grasplens.database.verify`.
"""

from __future__ import annotations

import os
import warnings
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import pyarrow as pa
import pyarrow.parquet as pq

from grasplens.database.layout import RUN_FILE, TRIALS_DIR, is_hidden
from grasplens.database.ledger import (
    LEDGER_FILE,
    Ledger,
    append_entries,
    cut_torn_tail,
    doc_run_id,
    file_sha256,
    new_ledger,
    part_run_id,
    read_ledger,
)
from grasplens.errors import DatabaseError, GraspLensWarning

__all__ = ["part_files", "settle"]

_SHOWN = 3  # files a message names before "and N more"


def part_files(out: Path, data_dir: str) -> dict[str, Path]:
    """Every ``*.parquet`` file under ``out/data_dir`` that readers see (hidden ones aside), by
    its path relative to ``out`` (POSIX separators, as the ledger records them)."""
    found: dict[str, Path] = {}
    root = out / data_dir
    for dirpath, dirnames, filenames in os.walk(root):
        dirnames[:] = sorted(d for d in dirnames if not is_hidden(d))
        for name in sorted(filenames):
            if name.endswith(".parquet") and not is_hidden(name):
                path = Path(dirpath, name)
                found[path.relative_to(out).as_posix()] = path
    return found


def _names(paths: list[str]) -> str:
    shown = ", ".join(repr(p) for p in paths[:_SHOWN])
    return shown + (f" and {len(paths) - _SHOWN:,} more" if len(paths) > _SHOWN else "")


def _refuse(out: Path, problem: str, fix: str) -> DatabaseError:
    return DatabaseError(
        f"cannot resume {str(out)!r}: {problem}; {fix} (`grasplens db verify {out}` "
        "reports everything)"
    )


_DELETE = "delete it (the resume then simulates its trials again)"


def _unreadable(out: Path, rel: str, exc: Exception, fix: str) -> DatabaseError:
    return _refuse(out, f"part file {rel!r} cannot be read ({' '.join(str(exc).split())})", fix)


def _keys(out: Path, rel: str, path: Path, data_dir: str) -> set[tuple[Any, ...]]:
    columns = ["preshape", "hypothesis_id"] if data_dir == TRIALS_DIR else ["sample_id"]
    try:
        table = pq.read_table(path, columns=columns)
    except (OSError, pa.ArrowException) as exc:
        raise _unreadable(out, rel, exc, f"restore it from a backup, or {_DELETE}") from exc
    return set(zip(*(table.column(c).to_pylist() for c in columns), strict=True))


def _check_repeats(out: Path, candidates: list[str], files: dict[str, Path], data_dir: str) -> None:
    """Refuse a part to be ledgered that repeats a trial of another part in its folder (one
    pass over each such folder's keys, so a missing ledger's thousands of parts stay cheap)."""
    mine = set(candidates)
    folders = {files[rel].parent for rel in candidates}
    in_folder: dict[Path, list[str]] = {}
    for rel, path in files.items():
        if path.parent in folders:
            in_folder.setdefault(path.parent, []).append(rel)
    for folder in sorted(in_folder):
        owner: dict[tuple[Any, ...], str] = {}
        for rel in in_folder[folder]:
            for key in _keys(out, rel, files[rel], data_dir):
                other = owner.setdefault(key, rel)
                if other != rel and (rel in mine or other in mine):
                    copy, stored = (rel, other) if rel in mine else (other, rel)
                    raise _refuse(
                        out,
                        f"part file {copy!r} repeats trials stored in {stored!r} (a copy?)",
                        "delete the copy",
                    )


def _check_unledgered(
    out: Path, run_id: str, ledger: Ledger, files: dict[str, Path], data_dir: str
) -> list[str]:
    """The parts this run wrote that the ledger lacks and that may be ledgered now; refuses
    a part of another run, an unreadable one, one found gone before, one repeating trials."""
    candidates = []
    for rel, path in files.items():
        if rel in ledger.entries:
            continue
        try:
            owner = part_run_id(pq.read_schema(path))
        except (OSError, pa.ArrowException) as exc:
            raise _unreadable(out, rel, exc, _DELETE) from exc
        if owner != run_id:
            whose = f"run {owner}" if owner else "no run: it carries no run identity"
            raise _refuse(
                out,
                f"part file {rel!r} was not written by this run (it is from {whose}; this run "
                f"is {run_id})",
                f"move it out of {data_dir}/",
            )
        if rel in ledger.forgotten:
            raise _refuse(
                out,
                f"part file {rel!r} was missing at an earlier resume, which simulated its trials "
                "again, and is back now",
                "delete it (its trials are stored already)",
            )
        candidates.append(rel)
    _check_repeats(out, candidates, files, data_dir)
    return candidates


def settle(out: Path, doc: Mapping[str, Any], data_dir: str) -> None:
    """Bring the ledger of ``out`` up to date with its part files before a resume writes (see
    the module docstring). Call it holding the run's lock; a run without identity is left as
    it is.

    Raises
    ------
    DatabaseError
        The ledger is damaged, a committed part changed size, or a part the ledger lacks is
        another run's, unreadable, back after it was forgotten, or repeats stored trials.

    Warns
    -----
    GraspLensWarning
        Committed parts are gone (their trials are simulated again), or the ledger was missing
        and is made anew from this run's parts.
    """
    run_id = doc_run_id(doc, out / RUN_FILE)
    if run_id is None:
        return
    ledger = read_ledger(out, run_id)
    if ledger.state == "damaged":
        raise _refuse(out, ledger.problem or LEDGER_FILE, f"restore {LEDGER_FILE} from a backup")
    if ledger.torn:
        cut_torn_tail(out)
    if ledger.state == "missing":
        try:
            new_ledger(out)
        except OSError as exc:
            raise DatabaseError(f"cannot create {str(out / LEDGER_FILE)!r}: {exc}") from exc
    files = part_files(out, data_dir)
    prefix = f"{data_dir}/"
    committed = {p: e for p, e in ledger.entries.items() if p.startswith(prefix)}
    changed = [
        f"{p!r} ({e.bytes:,} bytes committed, {files[p].stat().st_size:,} now)"
        for p, e in committed.items()
        if p in files and files[p].stat().st_size != e.bytes
    ]
    if changed:
        raise _refuse(
            out,
            f"committed part file {changed[0]} changed since it was written"
            + (f" ({len(changed)} changed in all)" if len(changed) > 1 else ""),
            f"restore it from a backup, or {_DELETE}",
        )
    records: list[dict[str, Any]] = []
    for rel in _check_unledgered(out, run_id, ledger, files, data_dir):
        path = files[rel]
        rows = pq.read_metadata(path).num_rows
        size = path.stat().st_size
        records.append({"part": rel, "rows": rows, "bytes": size, "sha256": file_sha256(path)})
    gone = sorted(p for p in committed if p not in files)
    records += [{"forget": p, "reason": "missing at resume"} for p in gone]
    append_entries(out, records, run_id)
    if ledger.state == "missing":
        warnings.warn(
            f"{str(out)!r} had no {LEDGER_FILE}; it is made anew from this run's part files "
            "(a part deleted before now cannot be noticed any more)",
            GraspLensWarning,
            stacklevel=3,
        )
    if gone:
        rows = sum(committed[p].rows for p in gone)
        warnings.warn(
            f"{str(out)!r}: {len(gone):,} committed part file(s) are missing ({_names(gone)}; "
            f"{rows:,} trials); the resume simulates those trials again",
            GraspLensWarning,
            stacklevel=3,
        )

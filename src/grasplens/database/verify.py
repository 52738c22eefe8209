"""Checking a grasp database against itself and its plan: what ``grasplens db verify`` reports.

A database can hold rows it should not: a trial stored twice (two writers at once, a copied part
file, another seed's part), rows outside the run's plan (a backup folder such as
``trials/object=mug.bak/``, a part of another run), too few rows (a run stopped early), a file
whose bytes changed, or a file in ``trials/`` that is not a part file. :func:`verify` finds all
of these, names the files that hold them, and counts the part files per partition. The readers
(:mod:`grasplens.database.reader`) run the cheap part of it, on the key columns they read
anyway, before they return anything. This module never changes a database.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc
import pyarrow.parquet as pq

from grasplens.database.layout import (
    RUN_FILE,
    TRIALS_DIR,
    is_hidden,
    part_file_partition,
    read_run_file,
    run_plan,
)
from grasplens.database.lock import writer_of
from grasplens.database.schema import (
    KEY_COLUMNS,
    PARTITION_COLUMNS,
    REQUIRED_COLUMNS,
    TRIAL_SCHEMA,
)
from grasplens.errors import DatabaseError

__all__ = [
    "KeyFindings",
    "PartitionFiles",
    "VerifyReport",
    "check_keys",
    "incomplete_text",
    "resume_command",
    "verify",
    "verify_folder",
]

#: Examples and file names a report lists per problem (the counts are always complete).
MAX_EXAMPLES = 5
_DATA_SCHEMA = pa.schema([f for f in TRIAL_SCHEMA if f.name not in PARTITION_COLUMNS])


@dataclass(frozen=True)
class PartitionFiles:
    """The part files of one partition folder: how many, their rows and bytes."""

    object: str
    gripper: str
    context: str
    files: int
    rows: int
    bytes: int


@dataclass(frozen=True)
class VerifyReport:
    """What :func:`verify` found in a database; paths are relative to ``out``.

    Counts are trials (rows). ``planned``/``complete_rows`` are None without a recorded plan.
    ``duplicate_rows`` counts the extra copies (a key stored 3 times adds 2), ``duplicate_keys``
    the keys stored more than once. ``corrupt_files`` pairs each unreadable part file with the
    reason; its rows are counted nowhere. ``stray_files`` are files readers would include that
    are not part files; ``hidden_files`` are skipped by every reader (temp files of a killed or
    running writer, a ``.DS_Store``). ``writer`` describes the process writing the database
    now, if any; ``command`` is the one that resumes it.
    """

    out: str
    plan_recorded: bool
    planned: int | None
    stored_rows: int
    complete_rows: int | None
    duplicate_rows: int
    duplicate_keys: int
    duplicate_examples: tuple[tuple[str, str, str, str, int], ...]
    duplicate_files: tuple[str, ...]
    outside_rows: int
    outside_examples: tuple[str, ...]
    outside_files: tuple[str, ...]
    missing_examples: tuple[str, ...]
    corrupt_files: tuple[tuple[str, str], ...]
    stray_files: tuple[str, ...]
    hidden_files: tuple[str, ...]
    partitions: tuple[PartitionFiles, ...] = field(default=())
    writer: str | None = None
    checked: str = "full"
    command: str = "grasplens simulate"

    @property
    def ok(self) -> bool:
        """No duplicates, no rows outside the plan, no corrupt or stray files."""
        problems = (self.duplicate_rows, self.outside_rows, self.corrupt_files, self.stray_files)
        return not any(problems)

    @property
    def complete(self) -> bool:
        """Every planned trial is stored (true when no plan is recorded)."""
        return self.planned is None or self.complete_rows == self.planned

    def errors(self) -> list[str]:
        """One line per problem that makes the database untrustworthy (empty when ``ok``)."""
        lines = []
        if self.duplicate_rows:
            first = self.duplicate_examples[0] if self.duplicate_examples else None
            lines.append(
                f"duplicates: {self.duplicate_keys:,} (object, gripper, preshape, context, "
                f"hypothesis_id) key(s) stored more than once ({self.duplicate_rows:,} extra "
                f"row(s); first {_key_text(first)}), in {_files_text(self.duplicate_files)}; "
                "delete the copied part files (a resume re-simulates what is then missing)"
            )
        if self.outside_rows:
            lines.append(
                f"outside the plan: {self.outside_rows:,} row(s) the run did not plan "
                f"({'; '.join(self.outside_examples)}), in {_files_text(self.outside_files)}; "
                f"move them out of {TRIALS_DIR}/"
            )
        for path, reason in self.corrupt_files:
            lines.append(
                f"corrupt: part file {path!r}: {reason}; restore it or delete it (a resume "
                "re-simulates its trials)"
            )
        if self.stray_files:
            lines.append(
                f"stray: {_files_text(self.stray_files)} in {TRIALS_DIR}/ "
                f"{'is' if len(self.stray_files) == 1 else 'are'} not part file(s) "
                "(object=<o>/gripper=<g>/context=<c>/<name>.parquet) but readers would include "
                f"them; move them out of {TRIALS_DIR}/"
            )
        return lines

    def incomplete_message(self) -> str | None:
        """The line saying how many planned trials are missing, or None when complete."""
        if self.complete:
            return None
        return incomplete_text(self.out, self.complete_rows or 0, self.planned or 0, self.command)

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON-ready values, with ``ok``, ``complete`` and ``errors`` added."""
        doc = asdict(self)
        doc["duplicate_examples"] = [list(k) for k in self.duplicate_examples]
        doc["corrupt_files"] = [{"path": p, "reason": r} for p, r in self.corrupt_files]
        doc["partitions"] = [asdict(p) for p in self.partitions]
        for name in ("duplicate_files", "outside_examples", "outside_files", "missing_examples",
                     "stray_files", "hidden_files"):  # fmt: skip
            doc[name] = list(doc[name])
        doc.update(ok=self.ok, complete=self.complete, errors=self.errors())
        return doc

    def to_text(self) -> str:
        """The report as lines of text, ending with OK or the number of problems."""
        n_files = sum(p.files for p in self.partitions)
        n_bytes = sum(p.bytes for p in self.partitions)
        lines = [f"grasp database {self.out}"]
        if self.writer:
            lines.append(f"being written now by {self.writer}: counts may still change")
        lines.append(
            f"part files: {n_files:,} in {len(self.partitions):,} partition(s), "
            f"{self.stored_rows:,} rows, {_size(n_bytes)}"
        )
        for p in self.partitions:
            lines.append(
                f"  object={p.object} gripper={p.gripper} context={p.context}: "
                f"{p.files:,} file(s), {p.rows:,} rows, {_size(p.bytes)}"
            )
        if not self.plan_recorded:
            lines.append(
                "plan: no plan recorded (older run.json): only duplicates and file integrity "
                "checked"
            )
        elif self.complete:
            lines.append(f"complete: {self.complete_rows:,} of {self.planned:,} planned trials")
        else:
            tail = _missing_tail(self.out, self.complete_rows or 0, self.planned or 0, self.command)
            lines.append(f"incomplete: {tail}")
            lines += [f"  {m}" for m in self.missing_examples]
        what = "page checksums, schema" if self.checked == "full" else "footers, key columns"
        readable = n_files - len(self.corrupt_files)
        lines.append(f"integrity: {readable:,} of {n_files:,} part file(s) read ({what})")
        if self.hidden_files:
            lines.append(
                f"hidden: {_files_text(self.hidden_files)} (skipped by every reader; temp "
                "files of a killed writer are removed by the next resume)"
            )
        errors = self.errors()
        lines += [f"error: {e}" for e in errors]
        lines.append("OK" if not errors else f"{len(errors)} problem(s) found")
        return "\n".join(lines)

    def __str__(self) -> str:
        return self.to_text()


def _size(n: int) -> str:
    for unit in ("B", "kB", "MB", "GB"):
        if n < 1000 or unit == "GB":
            return f"{n:,} {unit}" if unit == "B" else f"{n:.1f} {unit}"
        n /= 1000
    raise AssertionError("unreachable")


def _key_text(key: Sequence[Any] | None) -> str:
    if key is None:
        return "-"
    return "/".join(str(v) for v in key)


def _files_text(files: Sequence[str]) -> str:
    shown = ", ".join(repr(f) for f in files[:MAX_EXAMPLES])
    more = len(files) - MAX_EXAMPLES
    return shown + (f" and {more:,} more file(s)" if more > 0 else "")


def resume_command(config: Mapping[str, Any]) -> str:
    """The command that wrote a run: ``grasplens robustness`` for a neighbourhood database."""
    return "grasplens robustness" if config.get("neighbourhood") else "grasplens simulate"


def incomplete_text(
    out: str, stored: int, planned: int, command: str = "grasplens simulate"
) -> str:
    """``'OUT' is incomplete: 18,400 of 20,000 planned trials stored; rerun ...``."""
    return f"{out!r} is incomplete: {_missing_tail(out, stored, planned, command)}"


def _missing_tail(out: str, stored: int, planned: int, command: str) -> str:
    return (
        f"{stored:,} of {planned:,} planned trials stored; rerun the same `{command}` command "
        f"with --out {out} to finish"
    )


# ------------------------------------------------------------------------------------ key checks
@dataclass(frozen=True)
class KeyFindings:
    """The key-column part of a verification (see :func:`check_keys`)."""

    rows: int
    duplicate_rows: int
    duplicate_keys: int
    duplicate_examples: tuple[tuple[str, str, str, str, int], ...]
    duplicate_positions: np.ndarray  # (m,) int: rows of keys stored more than once
    outside_rows: int
    outside_examples: tuple[str, ...]
    outside_positions: np.ndarray  # (k,) int: rows outside the plan
    planned: int | None
    complete_rows: int | None
    missing_examples: tuple[str, ...]

    @property
    def ok(self) -> bool:
        return not (self.duplicate_rows or self.outside_rows)


def _planned_ids(plan: Mapping[str, Any]) -> np.ndarray | None:
    """(n,) int64 distinct planned ids, or None when they are range(hypotheses)."""
    ids = plan["hypothesis_ids"]
    return None if ids is None else np.unique(np.asarray(ids, dtype=np.int64))


def _n_ids(plan: Mapping[str, Any]) -> int:
    ids = _planned_ids(plan)
    return int(plan["hypotheses"]) if ids is None else len(ids)


def _outside_mask(keys: pa.Table, plan: Mapping[str, Any]) -> np.ndarray:
    """(rows,) bool: rows whose key is not a planned one."""

    def not_in(column: str, values: Sequence[Any], typ: pa.DataType) -> pa.ChunkedArray:
        return pc.invert(pc.is_in(keys.column(column), value_set=pa.array(values, type=typ)))

    hid = keys.column("hypothesis_id")
    planned = _planned_ids(plan)
    if planned is None:
        bad_id = pc.or_(pc.less(hid, 0), pc.greater_equal(hid, int(plan["hypotheses"])))
    else:
        bad_id = not_in("hypothesis_id", planned, pa.int64())
    bad = pc.or_(
        pc.or_(not_in("object", plan["objects"], pa.string()), bad_id),
        pc.or_(
            pc.not_equal(keys.column("gripper"), pa.scalar(plan["gripper"], pa.string())),
            pc.or_(
                not_in("preshape", plan["preshapes"], pa.string()),
                not_in("context", plan["contexts"], pa.string()),
            ),
        ),
    )
    return np.asarray(bad.to_numpy(zero_copy_only=False), dtype=bool)


def _outside_examples(keys: pa.Table, mask: np.ndarray, plan: Mapping[str, Any]) -> list[str]:
    """One phrase per outside (object, gripper, preshape, context) group, most rows first."""
    outside = keys.filter(pa.array(mask))
    groups = outside.group_by(list(KEY_COLUMNS[:4])).aggregate(
        [("hypothesis_id", "count"), ("hypothesis_id", "min"), ("hypothesis_id", "max")]
    )
    rows = sorted(groups.to_pylist(), key=lambda r: -r["hypothesis_id_count"])
    planned = _planned_ids(plan)
    id_text = (
        f"0..{int(plan['hypotheses']) - 1}" if planned is None else f"{len(planned):,} listed ids"
    )
    examples = []
    for row in rows[:MAX_EXAMPLES]:
        reasons = [
            f"{name} {row[name]!r} is not one of {list(allowed)}"
            for name, allowed in (
                ("object", plan["objects"]),
                ("preshape", plan["preshapes"]),
                ("context", plan["contexts"]),
            )
            if row[name] not in allowed
        ]
        if row["gripper"] != plan["gripper"]:
            reasons.append(f"gripper {row['gripper']!r} is not {plan['gripper']!r}")
        if not reasons:
            reasons.append(
                f"hypothesis ids {row['hypothesis_id_min']}..{row['hypothesis_id_max']} are "
                f"not all planned ({id_text})"
            )
        key = "/".join(row[c] for c in KEY_COLUMNS[:4])
        examples.append(f"{key}: {row['hypothesis_id_count']:,} row(s), {', '.join(reasons)}")
    return examples


def _missing_examples(
    keys: pa.Table, counted: np.ndarray, plan: Mapping[str, Any]
) -> tuple[str, ...]:
    """'object/gripper/preshape/context: n of m' for the first planned groups that lack rows."""
    have: dict[tuple[str, ...], int] = {}
    counts = (
        keys.filter(pa.array(counted))
        .group_by(list(KEY_COLUMNS[:4]))
        .aggregate([("hypothesis_id", "count")])
    )
    for row in counts.to_pylist():
        have[tuple(row[c] for c in KEY_COLUMNS[:4])] = row["hypothesis_id_count"]
    n = _n_ids(plan)
    lines = []
    for obj in plan["objects"]:
        for preshape in plan["preshapes"]:
            for context in plan["contexts"]:
                key = (obj, plan["gripper"], preshape, context)
                stored = have.get(key, 0)
                if stored < n:
                    lines.append(f"{'/'.join(key)}: {stored:,} of {n:,}")
                    if len(lines) == MAX_EXAMPLES:
                        return tuple(lines)
    return tuple(lines)


def _repeats(keys: pa.Table) -> tuple[np.ndarray, np.ndarray]:
    """(rows,) bool: the row repeats the key of an earlier row; (k,) int: each repeated key's
    first row. Keys are sorted by (partition code, id) with numpy, not by strings."""
    n = keys.num_rows
    group = np.zeros(n, dtype=np.int64)
    for column in KEY_COLUMNS[:4]:
        encoded = pc.dictionary_encode(keys.column(column).combine_chunks())
        code = encoded.indices.to_numpy(zero_copy_only=False).astype(np.int64)
        group = group * len(encoded.dictionary) + code
    hid = keys.column("hypothesis_id").to_numpy(zero_copy_only=False)
    low, span = int(hid.min()), int(hid.max()) - int(hid.min()) + 1
    if (int(group.max()) + 1) * span < 2**62:  # one int64 key: a single (fast) sort
        combined = group * span + (hid - low)
        order = np.argsort(combined, kind="stable")
        ranked = combined[order]
        same = ranked[1:] == ranked[:-1]
    else:
        order = np.lexsort((hid, group))
        group, hid = group[order], hid[order]
        same = (group[1:] == group[:-1]) & (hid[1:] == hid[:-1])
    repeat = np.zeros(n, dtype=bool)
    repeat[order[1:][same]] = True
    # In sorted order a key's first row is the one just before its first repeat.
    starts = np.flatnonzero(same & ~np.r_[False, same[:-1]])
    return repeat, order[starts]


def check_keys(
    keys: pa.Table, plan: Mapping[str, Any] | None, *, detail: bool = True
) -> KeyFindings:
    """Duplicates, rows outside ``plan`` and completeness, from the key columns alone.

    keys : the columns :data:`KEY_COLUMNS` of every stored row, in any order; O(rows log rows)
        on integer codes, about 5 ms for 100k rows.
    detail : also list which planned groups lack rows (costs a group-by when incomplete).
    """
    n = keys.num_rows
    if n > 1:
        repeat, firsts = _repeats(keys)
    else:
        repeat, firsts = np.zeros(n, dtype=bool), np.zeros(0, dtype=np.int64)
    duplicate_rows = int(np.count_nonzero(repeat))
    duplicate_keys, examples, positions = len(firsts), (), np.zeros(0, dtype=np.int64)
    if duplicate_rows:
        ranked = np.sort(firsts)  # examples in row order, e.g. the first file's first
        examples = tuple(
            tuple(keys.column(c)[int(i)].as_py() for c in KEY_COLUMNS)
            for i in ranked[:MAX_EXAMPLES]
        )
        involved = repeat.copy()
        involved[firsts] = True
        positions = np.flatnonzero(involved)
    if plan is None:
        return KeyFindings(n, duplicate_rows, duplicate_keys, examples, positions, 0, (),
                           np.zeros(0, dtype=np.int64), None, None, ())  # fmt: skip
    outside = _outside_mask(keys, plan) if n else np.zeros(0, dtype=bool)
    outside_rows = int(np.count_nonzero(outside))
    counted = ~outside & ~repeat  # each planned key once
    complete_rows = int(np.count_nonzero(counted))
    planned = len(plan["objects"]) * len(plan["preshapes"]) * len(plan["contexts"])
    planned *= _n_ids(plan)
    missing = ()
    if detail and complete_rows < planned:
        missing = _missing_examples(keys, counted, plan)
    return KeyFindings(
        rows=n,
        duplicate_rows=duplicate_rows,
        duplicate_keys=duplicate_keys,
        duplicate_examples=examples,
        duplicate_positions=positions,
        outside_rows=outside_rows,
        outside_examples=tuple(_outside_examples(keys, outside, plan)) if outside_rows else (),
        outside_positions=np.flatnonzero(outside),
        planned=planned,
        complete_rows=complete_rows,
        missing_examples=missing,
    )


# ---------------------------------------------------------------------------------- whole files
def _schema_problem(schema: pa.Schema) -> str | None:
    """Why a part file's columns are not those grasplens writes, or None."""
    unknown = [n for n in schema.names if n not in _DATA_SCHEMA.names]
    if unknown:
        return f"unknown column(s) {unknown}; expected columns of TRIAL_SCHEMA"
    for f in schema:
        expected = _DATA_SCHEMA.field(f.name).type
        if not f.type.equals(expected):
            return f"column {f.name!r} is {f.type}, expected {expected}"
    lacking = [n for n in REQUIRED_COLUMNS if n not in schema.names and n in _DATA_SCHEMA.names]
    if lacking:
        return f"lacks required column(s) {lacking}"
    return None


@dataclass
class _Scan:
    parts: list[str] = field(default_factory=list)  # relative to out
    keys: list[pa.Table] = field(default_factory=list)
    corrupt: list[tuple[str, str]] = field(default_factory=list)
    stray: list[str] = field(default_factory=list)
    hidden: list[str] = field(default_factory=list)
    partitions: dict[tuple[str, str, str], list[int]] = field(default_factory=dict)


def _scan(out: Path, full: bool) -> _Scan:
    """Every file under ``out/trials``: part files opened (read whole when ``full``, with page
    checksums), their key columns gathered with the file index; the rest classified."""
    scan = _Scan()
    trials = out / TRIALS_DIR
    for dirpath, dirnames, filenames in os.walk(trials):
        dirnames.sort()
        for name in sorted(filenames):
            path = Path(dirpath, name)
            relative = path.relative_to(trials)
            shown = str(Path(TRIALS_DIR, relative))
            if is_hidden(relative):
                scan.hidden.append(shown)
                continue
            partition = part_file_partition(relative)
            if partition is None:
                scan.stray.append(shown)
                continue
            stats = scan.partitions.setdefault(partition, [0, 0, 0])
            stats[0] += 1
            try:
                stats[2] += path.stat().st_size
                reader = pq.ParquetFile(path, page_checksum_verification=True)
                problem = _schema_problem(reader.schema_arrow)
                if problem is not None:
                    scan.corrupt.append((shown, problem))
                    continue
                columns = None if full else ["preshape", "hypothesis_id"]
                table = reader.read(columns=columns)
            except (OSError, pa.ArrowException, ValueError) as exc:
                scan.corrupt.append((shown, " ".join(str(exc).split())))
                continue
            stats[1] += table.num_rows
            index = len(scan.parts)
            scan.parts.append(shown)
            n = table.num_rows
            scan.keys.append(
                pa.table(
                    {
                        "object": pa.array([partition[0]] * n, pa.string()),
                        "gripper": pa.array([partition[1]] * n, pa.string()),
                        "preshape": table.column("preshape"),
                        "context": pa.array([partition[2]] * n, pa.string()),
                        "hypothesis_id": table.column("hypothesis_id"),
                        "file": pa.array(np.full(n, index, dtype=np.int32)),
                    }
                )
            )
    return scan


def _key_table(scan: _Scan) -> pa.Table:
    schema = pa.schema(
        [*(TRIAL_SCHEMA.field(c).remove_metadata() for c in KEY_COLUMNS), ("file", pa.int32())]
    )
    tables = [t.cast(schema) for t in scan.keys]
    return pa.concat_tables(tables) if tables else schema.empty_table()


def _files_of(table: pa.Table, positions: np.ndarray, parts: list[str]) -> tuple[str, ...]:
    if not len(positions):
        return ()
    index = table.column("file").to_numpy()[positions]
    return tuple(parts[i] for i in np.unique(index))


def verify_folder(out: Path, doc: Mapping[str, Any], *, full: bool) -> VerifyReport:
    """:func:`verify` of an output folder whose run.json ``doc`` is already read.

    full : read every part file whole (page checksums of every column); else only footers and
        the key columns (what the readers do, to name the files of a problem they found).
    """
    plan = run_plan(doc, out / RUN_FILE)
    scan = _scan(out, full)
    keys = _key_table(scan)
    found = check_keys(keys, plan)
    writer = writer_of(out)
    return VerifyReport(
        out=str(out),
        plan_recorded=plan is not None,
        planned=found.planned,
        stored_rows=found.rows,
        complete_rows=found.complete_rows,
        duplicate_rows=found.duplicate_rows,
        duplicate_keys=found.duplicate_keys,
        duplicate_examples=found.duplicate_examples,
        duplicate_files=_files_of(keys, found.duplicate_positions, scan.parts),
        outside_rows=found.outside_rows,
        outside_examples=found.outside_examples,
        outside_files=_files_of(keys, found.outside_positions, scan.parts),
        missing_examples=found.missing_examples,
        corrupt_files=tuple(scan.corrupt),
        stray_files=tuple(scan.stray),
        hidden_files=tuple(scan.hidden),
        partitions=tuple(
            PartitionFiles(o, g, c, files, rows, size)
            for (o, g, c), (files, rows, size) in sorted(scan.partitions.items())
        ),
        writer=None if writer is None else writer.describe(),
        checked="full" if full else "keys",
        command=resume_command(doc["config"]),
    )


def verify(out: str | os.PathLike[str]) -> VerifyReport:
    """Check every part file of a database and every row's key against the run's plan.

    Reads each part file whole with Parquet page checksums verified and its schema checked;
    finds (object, gripper, preshape, context, hypothesis_id) keys stored more than once, rows
    outside the plan recorded in ``run.json`` and how many planned rows are missing, with the
    files that hold each problem; lists files in ``trials/`` that are not part files. Without a
    recorded plan (run.json of an older version), only duplicates and file integrity are checked.

    Raises
    ------
    DatabaseError
        ``out`` is missing, has no readable ``run.json``, or its plan is malformed.
    """
    out = Path(out)
    run_file = out / RUN_FILE
    if not out.is_dir() or not run_file.is_file():
        raise DatabaseError(
            f"no grasp database at {str(out)!r}: expected a folder with {RUN_FILE} (the --out "
            "folder of a grasplens run)"
        )
    return verify_folder(out, read_run_file(run_file), full=True)

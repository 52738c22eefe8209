"""The result of checking a grasp database: :class:`VerifyReport` and its text.

A :class:`VerifyReport` holds what :func:`grasplens.database.verify` found (duplicates, rows
outside the plan, missing trials, corrupt, stray and hidden files, part files per partition) and
renders it: one error line per problem (:meth:`VerifyReport.errors`), the whole report as text
for ``grasplens db verify`` or as plain JSON values, and the one line that says a run is
incomplete and which command finishes it (also used by the readers' warning). This module only
describes findings; finding them is :mod:`grasplens.database.key_checks` (the key columns) and
:mod:`grasplens.database.verify` (the files).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, field
from typing import Any

from grasplens.database.layout import TRIALS_DIR

__all__ = [
    "MAX_EXAMPLES",
    "PartitionFiles",
    "VerifyReport",
    "incomplete_text",
    "resume_command",
]

#: Examples and file names a report lists per problem (the counts are always complete).
MAX_EXAMPLES = 5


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


def _size(n: float) -> str:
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

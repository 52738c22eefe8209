"""The result of checking a grasp database: :class:`VerifyReport`, its status and its text.

A :class:`VerifyReport` holds what :func:`grasplens.database.verify` found (committed part files
lost or changed, parts of another run, duplicates, rows outside the plan, missing trials,
corrupt, stray and hidden files, part files per partition) and renders it: one status
(:data:`EXIT_CODES`: complete, unfinished, lost, foreign, damaged) said in one line, one error
line per problem (:meth:`VerifyReport.errors`), the whole report as text for
``grasplens db verify`` or as plain JSON values, and the one line that says a run is
incomplete and which command finishes it (also used by the readers' warning). This module only
describes findings; finding them is :mod:`grasplens.database.key_checks` (the key columns) and
:mod:`grasplens.database.verify` (the files).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, field
from typing import Any

from grasplens._numbers import UNDEFINED
from grasplens.database.layout import TRIALS_DIR
from grasplens.database.ledger import LEDGER_FILE

__all__ = [
    "EXIT_CODES",
    "MAX_EXAMPLES",
    "PartitionFiles",
    "VerifyReport",
    "incomplete_text",
    "resume_command",
]

#: Examples and file names a report lists per problem (the counts are always complete).
MAX_EXAMPLES = 5

#: The status of a database and the exit code ``grasplens db verify`` gives it, worst last:
#: ``complete`` (every planned trial stored, in the files the run committed); ``unfinished``
#: (trials missing, or a part not yet in the ledger: rerun the same command to finish);
#: ``lost`` (a committed part file is missing or its bytes changed); ``foreign`` (a part file,
#: or rows, not of this run: another run's identity or none, a row outside the plan);
#: ``damaged`` (a file that does not read or is not a part file, a trial stored twice, the
#: ledger missing or unreadable). With several problems the status is the first of lost,
#: foreign, damaged, unfinished. 1 stays the exit code of a folder that is not a database at
#: all, 2 of a usage error.
EXIT_CODES: dict[str, int] = {"complete": 0, "unfinished": 3, "lost": 4, "foreign": 5, "damaged": 6}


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

    ``run_id`` is the run's identity (None: a run.json older than identities, ``ledger`` is
    then "none"); ``ledger`` the ledger's state ("ok", "none", "missing", "damaged", with
    ``ledger_problem``) and ``committed_files`` its entries. ``lost_files`` pairs each
    committed part file that is gone or changed with how; ``foreign_files`` each part file the
    ledger lacks that is another run's (or no run's) with whose; ``unledgered_files`` are this
    run's parts that a kill kept out of the ledger (a resume ledgers them). Neither lost nor
    foreign files' rows are counted.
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
    run_id: str | None = None
    ledger: str = "none"
    ledger_problem: str | None = None
    committed_files: int = 0
    lost_files: tuple[tuple[str, str], ...] = ()
    foreign_files: tuple[tuple[str, str], ...] = ()
    unledgered_files: tuple[str, ...] = ()

    @property
    def ok(self) -> bool:
        """Nothing lost, foreign or damaged (the database may still be unfinished)."""
        return self.status in ("complete", "unfinished")

    @property
    def status(self) -> str:
        """One of :data:`EXIT_CODES`' names; see there."""
        if self.lost_files:
            return "lost"
        if self.foreign_files or self.outside_rows:
            return "foreign"
        if (
            self.duplicate_rows
            or self.corrupt_files
            or self.stray_files
            or self.ledger in ("missing", "damaged")
        ):
            return "damaged"
        if not self.complete or self.unledgered_files:
            return "unfinished"
        return "complete"

    @property
    def exit_code(self) -> int:
        """The exit code of ``grasplens db verify`` (:data:`EXIT_CODES`)."""
        return EXIT_CODES[self.status]

    def status_line(self) -> str:
        """The status and what to do, in one line: ``lost: ...; restore ...``."""
        status = self.status
        if status == "complete":
            if self.planned is None:
                stored = f"{self.stored_rows:,} trials stored (no plan recorded)"
            else:
                stored = f"{self.complete_rows:,} of {self.planned:,} planned trials stored"
            where = (
                f"in the {self.committed_files:,} part file(s) the run committed"
                if self.ledger == "ok"
                else "(no ledger: lost or replaced part files cannot be told)"
            )
            return f"complete: {stored}, {where}"
        if status == "unfinished":
            if not self.complete:
                tail = _missing_tail(
                    self.out, self.complete_rows or 0, self.planned or 0, self.command
                )
            else:
                tail = (
                    f"{len(self.unledgered_files):,} part file(s) of this run are not in "
                    f"{LEDGER_FILE} yet (the run was stopped); rerun the same `{self.command}` "
                    f"command with --out {self.out} to finish"
                )
            return f"unfinished: {tail}"
        errors = self.errors()
        more = f" (and {len(errors) - 1} more problem(s))" if len(errors) > 1 else ""
        first = {"lost": self._lost_text, "foreign": self._foreign_text}.get(status)
        return f"{status}: {first() if first else errors[0]}{more}"

    def _lost_text(self) -> str:
        path, how = self.lost_files[0]
        return (
            f"{len(self.lost_files):,} committed part file(s) missing or changed, first "
            f"{path!r}: {how}; restore them from a backup, or delete the changed ones and rerun "
            f"the same `{self.command}` command with --out {self.out} to simulate their trials "
            "again"
        )

    def _foreign_text(self) -> str:
        if not self.foreign_files:
            return self.errors()[0]
        path, whose = self.foreign_files[0]
        return (
            f"{len(self.foreign_files):,} part file(s) not written by this run, first "
            f"{path!r}: {whose}; move them out of {TRIALS_DIR}/ (a resume simulates what is "
            "then missing)"
        )

    @property
    def complete(self) -> bool:
        """Every planned trial is stored (true when no plan is recorded)."""
        return self.planned is None or self.complete_rows == self.planned

    def errors(self) -> list[str]:
        """One line per problem that makes the database untrustworthy (empty when ``ok``)."""
        lines = []
        if self.lost_files:
            lines.append(
                f"lost: {len(self.lost_files):,} committed part file(s) missing or changed: "
                + "; ".join(f"{p!r} {how}" for p, how in self.lost_files[:MAX_EXAMPLES])
                + _more(self.lost_files)
                + "; restore them from a backup, or delete the changed ones and rerun the same "
                f"`{self.command}` command with --out {self.out} to simulate their trials again"
            )
        if self.foreign_files:
            lines.append(
                f"foreign: {len(self.foreign_files):,} part file(s) not written by this run: "
                + "; ".join(f"{p!r} {whose}" for p, whose in self.foreign_files[:MAX_EXAMPLES])
                + _more(self.foreign_files)
                + f"; move them out of {TRIALS_DIR}/"
            )
        if self.ledger in ("missing", "damaged"):
            lines.append(
                f"ledger: {self.ledger_problem}; restore {LEDGER_FILE} from a backup, or rerun "
                f"the same `{self.command}` command with --out {self.out}, which makes it anew "
                "from this run's part files (a part lost before then goes unnoticed)"
            )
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
        doc["lost_files"] = [{"path": p, "reason": r} for p, r in self.lost_files]
        doc["foreign_files"] = [{"path": p, "reason": r} for p, r in self.foreign_files]
        doc["unledgered_files"] = list(self.unledgered_files)
        doc["partitions"] = [asdict(p) for p in self.partitions]
        for name in ("duplicate_files", "outside_examples", "outside_files", "missing_examples",
                     "stray_files", "hidden_files"):  # fmt: skip
            doc[name] = list(doc[name])
        doc.update(
            status=self.status,
            exit_code=self.exit_code,
            status_line=self.status_line(),
            ok=self.ok,
            complete=self.complete,
            errors=self.errors(),
        )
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
        readable = n_files - len(self.corrupt_files) - len(self.lost_files)
        lines.append(f"integrity: {readable:,} of {n_files:,} part file(s) read ({what})")
        lines.append(f"ledger: {self._ledger_text()}")
        if self.unledgered_files:
            lines.append(
                f"unledgered: {_files_text(self.unledgered_files)} (written by this run, not yet "
                f"in {LEDGER_FILE}: a resume records them)"
            )
        if self.hidden_files:
            lines.append(
                f"hidden: {_files_text(self.hidden_files)} (skipped by every reader; temp "
                "files of a killed writer are removed by the next resume)"
            )
        errors = self.errors()
        lines += [f"error: {e}" for e in errors]
        lines.append("OK" if not errors else f"{len(errors)} problem(s) found")
        lines.append(f"status: {self.status_line()}")
        return "\n".join(lines)

    def _ledger_text(self) -> str:
        if self.ledger == "none":
            return (
                "none (run.json of an older grasplens, without a run identity): lost or "
                "replaced part files cannot be told"
            )
        if self.ledger != "ok":
            return f"{self.ledger}: {self.ledger_problem}"
        checked = "sha256" if self.checked == "full" else "sizes"
        return (
            f"{self.committed_files:,} committed part file(s) of run {self.run_id} "
            f"({checked} checked)"
        )

    def __str__(self) -> str:
        return self.to_text()


def _size(n: float) -> str:
    for unit in ("B", "kB", "MB", "GB"):
        if n < 1000 or unit == "GB":
            return f"{n:,} {unit}" if unit == "B" else f"{n:.1f} {unit}"
        n /= 1000
    raise AssertionError("unreachable")


def _more(items: Sequence[Any]) -> str:
    extra = len(items) - MAX_EXAMPLES
    return f" and {extra:,} more" if extra > 0 else ""


def _key_text(key: Sequence[Any] | None) -> str:
    if key is None:
        return UNDEFINED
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

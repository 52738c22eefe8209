"""What a run committed: its identity in every part file and the ledger of its part files.

A run gets an identity when it starts (``run.json``'s ``"run_id"``, random hex), which every
part file it writes carries in its Parquet schema metadata (:data:`RUN_ID_KEY`). Once a part
file lands (after its atomic rename) one line is appended to ``OUT/ledger.jsonl``: the file's
path under ``OUT``, its rows, bytes and sha256, and the run's identity; a batch's lines go
together, after its last part landed. They are appended with one ``write`` to a file opened
``O_APPEND``, under an ``flock`` of the ledger and then fsynced,
so the pool's workers append side by side and a kill leaves at most a torn last line, which
readers ignore and the next resume cuts off. A kill between a part's rename and its line leaves
a part of this run that the ledger lacks: the next resume ledgers it after checking it (this
run's identity, readable, no trial it holds stored twice). A resume that finds a ledgered file
missing records that with a ``"forget"`` line and simulates its trials again.

With the ledger, :func:`grasplens.database.verify` and the readers tell apart a part that was
committed and is gone or changed (lost), a part of another run or of no run (foreign), and a
part this run wrote but did not ledger yet (a run to finish). A ``run.json`` without a
``run_id`` (written by an older grasplens) has no ledger, and none is started for it. This
module reads and appends the ledger and the identity; it decides nothing about a database:
:mod:`grasplens.database.verify` and :mod:`grasplens.database.reader` do.
"""

from __future__ import annotations

import fcntl
import hashlib
import json
import os
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TypeGuard

import pyarrow as pa
import pyarrow.parquet as pq

from grasplens._files import write_atomic
from grasplens.database.layout import RUN_FILE, read_run_file
from grasplens.errors import DatabaseError

__all__ = [
    "LEDGER_FILE",
    "RUN_ID_KEY",
    "Comparison",
    "Entry",
    "Ledger",
    "append_entries",
    "compare",
    "cut_torn_tail",
    "file_sha256",
    "new_ledger",
    "new_run_id",
    "part_run_id",
    "read_ledger",
    "run_id_of",
    "with_run_id",
]

#: The ledger of committed part files, beside run.json.
LEDGER_FILE = "ledger.jsonl"
#: The Parquet schema metadata key holding the identity of the run that wrote a part file.
RUN_ID_KEY = b"grasplens.run_id"
_READ_CHUNK = 1 << 20
#: The longest ledger line read: an entry is about 250 bytes (its part's path up to a few
#: hundred more).
_MAX_LINE = 64 * 1024


@dataclass(frozen=True)
class Entry:
    """One committed part file: its path under ``OUT`` (``trials/object=.../part-....parquet``),
    rows, size in bytes and sha256 (hex)."""

    part: str
    rows: int
    bytes: int
    sha256: str


@dataclass(frozen=True)
class Ledger:
    """A run's ledger as read.

    state : "ok"; "none" for a run without identity (an older run.json: no ledger is kept);
        "missing" when the run has an identity but ``ledger.jsonl`` is gone; "damaged" when a
        line (other than a torn last one) is not a ledger entry of this run (``problem`` says
        which).
    entries : the committed part files by path, those forgotten (found missing by a resume,
        whose trials were simulated again) left out.
    torn : the last line was cut short by a kill (ignored; the next resume cuts it off).
    """

    state: str
    entries: dict[str, Entry] = field(default_factory=dict)
    forgotten: frozenset[str] = frozenset()
    problem: str | None = None
    torn: bool = False


def new_run_id() -> str:
    """A fresh run identity: 32 random hex digits."""
    return os.urandom(16).hex()


# ---------------------------------------------------------------------------------- the identity
_RUN_IDS: dict[str, tuple[tuple[int, int, int], str | None]] = {}


def run_id_of(out: str | os.PathLike[str]) -> str | None:
    """The identity ``out/run.json`` records (None for a run.json written before identities).

    Cached per process while run.json is the same file (a resume replaces it by rename), so a
    writer pays one ``stat`` per commit, not a JSON parse of a plan that may list many ids.

    Raises
    ------
    DatabaseError
        run.json cannot be read, or its ``run_id`` is not a string.
    """
    path = Path(out, RUN_FILE)
    key = os.path.realpath(path)
    try:
        st = os.stat(path)
    except OSError as exc:
        raise DatabaseError(f"cannot read run configuration {str(path)!r}: {exc}") from exc
    stamp = (st.st_ino, st.st_mtime_ns, st.st_size)
    cached = _RUN_IDS.get(key)
    if cached is not None and cached[0] == stamp:
        return cached[1]
    run_id = doc_run_id(read_run_file(path), path)
    _RUN_IDS[key] = (stamp, run_id)
    return run_id


def doc_run_id(doc: Mapping[str, Any], path: Path) -> str | None:
    """The ``run_id`` of a parsed run.json ``doc`` read from ``path``, or None without one."""
    run_id = doc.get("run_id")
    if run_id is None:
        return None
    if not isinstance(run_id, str) or not run_id:
        raise DatabaseError(
            f"{str(path)!r}: run_id is {run_id!r}; expected the hex string the run was given "
            "when it started"
        )
    return run_id


def with_run_id(table: pa.Table, run_id: str | None) -> pa.Table:
    """``table`` with the run's identity in its schema metadata (as is without an identity)."""
    if run_id is None:
        return table
    metadata = dict(table.schema.metadata or {})
    metadata[RUN_ID_KEY] = run_id.encode()
    return table.replace_schema_metadata(metadata)


def part_run_id(schema: pa.Schema) -> str | None:
    """The identity a part file's Arrow schema carries, or None (not written by a run)."""
    value = (schema.metadata or {}).get(RUN_ID_KEY)
    if value is None:
        return None
    try:
        return value.decode()
    except UnicodeDecodeError:
        return repr(value)


def file_sha256(path: str | os.PathLike[str]) -> str:
    """The sha256 (hex) of a file's bytes. Raises OSError when it cannot be read."""
    digest = hashlib.sha256()
    with open(path, "rb") as handle:
        while chunk := handle.read(_READ_CHUNK):
            digest.update(chunk)
    return digest.hexdigest()


# ------------------------------------------------------------------------------------ the ledger
def new_ledger(out: str | os.PathLike[str]) -> None:
    """Create an empty ledger in ``out`` (before run.json, so a run with an identity has one).

    Raises OSError when it cannot be written.
    """
    write_atomic(Path(out, LEDGER_FILE), b"")


def _entry(doc: Any, run_id: str) -> Entry | str | None:
    """The entry of one parsed line, the path it forgets (a str), or None when the line is not
    a ledger line of this run."""
    if not isinstance(doc, dict) or doc.get("run") != run_id:
        return None
    if isinstance(doc.get("forget"), str):
        return str(doc["forget"])
    part, rows, size, sha = (doc.get(k) for k in ("part", "rows", "bytes", "sha256"))
    if not (isinstance(part, str) and isinstance(sha, str)):
        return None
    if not (_count(rows) and _count(size)):
        return None
    return Entry(part, rows, size, sha)


def _count(value: Any) -> TypeGuard[int]:
    return isinstance(value, int) and not isinstance(value, bool) and value >= 0


def read_ledger(out: str | os.PathLike[str], run_id: str | None) -> Ledger:
    """The ledger of ``out`` for the run ``run_id`` (see :class:`Ledger`; never raises for a
    missing or damaged ledger, which its ``state`` says)."""
    if run_id is None:
        return Ledger("none")
    path = Path(out, LEDGER_FILE)
    try:
        with path.open("rb") as file:
            return _read_entries(file, run_id)
    except FileNotFoundError:
        return Ledger("missing", problem=f"{LEDGER_FILE} is missing")
    except OSError as exc:
        return Ledger("damaged", problem=f"{LEDGER_FILE} cannot be read: {exc}")


def _read_entries(file: Any, run_id: str) -> Ledger:
    """The ledger in the open binary ``file``, read a line at a time (a line a run writes is a
    few hundred bytes; one over :data:`_MAX_LINE` bytes is damage, never read whole)."""
    entries: dict[str, Entry] = {}
    forgotten: set[str] = set()
    torn = False
    number = 0
    while line := file.readline(_MAX_LINE + 1):
        number += 1
        if not line.endswith(b"\n"):
            if len(line) > _MAX_LINE:
                return Ledger(
                    "damaged",
                    problem=f"{LEDGER_FILE} line {number} is longer than {_MAX_LINE:,} bytes; "
                    "expected the few hundred bytes of a ledger entry",
                )
            torn = True  # the bytes after the last newline: a line a kill cut short
            break
        line = line[:-1]
        try:
            parsed = _entry(json.loads(line), run_id)
        except (UnicodeDecodeError, json.JSONDecodeError, RecursionError):
            parsed = None  # RecursionError: nested thousands deep, not a line a run wrote
        if parsed is None:
            shown = line[:80].decode("utf-8", errors="replace")
            return Ledger(
                "damaged",
                problem=f"{LEDGER_FILE} line {number} is not a ledger entry of this run "
                f"(run {run_id}): {shown!r}",
            )
        if isinstance(parsed, str):
            forgotten.add(parsed)
            entries.pop(parsed, None)
        else:
            entries[parsed.part] = parsed
            forgotten.discard(parsed.part)
    return Ledger("ok", entries, frozenset(forgotten), torn=torn)


def _line(record: Mapping[str, Any]) -> bytes:
    return (json.dumps(dict(record), sort_keys=True, separators=(",", ":")) + "\n").encode()


def append_entries(
    out: str | os.PathLike[str], records: Iterable[Mapping[str, Any]], run_id: str
) -> None:
    """Append ledger lines (entries ``{part, rows, bytes, sha256}`` or ``{forget, reason}``),
    each stamped with ``run_id``, in one ``write`` under the ledger's flock, then fsync.

    Raises
    ------
    DatabaseError
        The ledger cannot be opened or written (the message names it).
    """
    payload = b"".join(_line({**r, "run": run_id}) for r in records)
    if not payload:
        return
    path = Path(out, LEDGER_FILE)
    flags = os.O_WRONLY | os.O_APPEND | os.O_CREAT | getattr(os, "O_CLOEXEC", 0)
    try:
        fd = os.open(path, flags, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX)  # writers of one run append side by side
            written = os.write(fd, payload)
            while written < len(payload):  # a short write (a full disk, a signal)
                written += os.write(fd, payload[written:])
            os.fsync(fd)
        finally:
            os.close(fd)
    except OSError as exc:
        raise DatabaseError(f"cannot append to the ledger {str(path)!r}: {exc}") from exc


def cut_torn_tail(out: str | os.PathLike[str]) -> bool:
    """Cut a torn last line off the ledger (only under the run's lock); whether one was cut.

    Raises
    ------
    DatabaseError
        The ledger cannot be read or rewritten.
    """
    path = Path(out, LEDGER_FILE)
    try:
        data = path.read_bytes()
        if not data or data.endswith(b"\n"):
            return False
        write_atomic(path, data[: data.rfind(b"\n") + 1])
    except OSError as exc:
        raise DatabaseError(f"cannot repair the ledger {str(path)!r}: {exc}") from exc
    return True


# ------------------------------------------------------------------- the ledger against the disk
@dataclass(frozen=True)
class Comparison:
    """The part files on disk against the ledger, as :func:`compare` found them (paths under
    ``OUT``). ``lost``: committed files missing or of another size, with how; ``foreign``:
    files the ledger lacks that are another run's or no run's, with whose; ``unreadable``:
    files the ledger lacks whose footer does not read, with why; ``unledgered``: this run's
    files that a kill kept out of the ledger."""

    ledger: Ledger
    lost: tuple[tuple[str, str], ...] = ()
    foreign: tuple[tuple[str, str], ...] = ()
    unreadable: tuple[tuple[str, str], ...] = ()
    unledgered: tuple[str, ...] = ()

    def refusal(self, out: str | os.PathLike[str], command: str, data_dir: str) -> str | None:
        """The one line that refuses the data (what is wrong, the first file, what to do), or
        None when nothing is lost, foreign or unreadable and the ledger is sound."""
        if self.ledger.state in ("missing", "damaged"):
            return (
                f"ledger: {self.ledger.problem}; restore {LEDGER_FILE} from a backup, or rerun "
                f"the same `{command}` command with --out {out}, which makes it anew from this "
                "run's part files"
            )
        if self.lost:
            path, how = self.lost[0]
            return (
                f"lost: {len(self.lost):,} committed part file(s) missing or changed, first "
                f"{path!r} ({how}); restore them from a backup, or delete the changed ones and "
                f"rerun the same `{command}` command with --out {out} to simulate their "
                "trials again"
            )
        if self.foreign:
            path, whose = self.foreign[0]
            return (
                f"foreign: {len(self.foreign):,} part file(s) not written by this run, first "
                f"{path!r} ({whose}); move them out of {data_dir}/"
            )
        if self.unreadable:
            path, why = self.unreadable[0]
            return (
                f"corrupt: part file {path!r}: {why}; restore it or delete it (a resume "
                "re-simulates its trials)"
            )
        return None


def compare(
    out: str | os.PathLike[str],
    run_id: str | None,
    files: Mapping[str, str | os.PathLike[str]],
    data_dir: str,
    ledger: Ledger | None = None,
) -> Comparison:
    """The part files ``files`` (path under ``out`` -> file) of the folder ``data_dir`` against
    the run's ledger, cheaply: committed files by size, the others by the identity in their
    footer (the full check, every sha256, is :func:`grasplens.database.verify`'s). A run without
    identity compares nothing.

    ledger : the run's ledger, read *before* ``files`` were listed (None: read here, which is
        right only when no run writes ``out`` now). A part lands before its ledger line, so a
        ledger read first names only files the listing holds; one read after could name a
        part committed since, which the listing lacks: not lost, merely new.
    """
    if ledger is None:
        ledger = read_ledger(out, run_id)
    if run_id is None or ledger.state != "ok":
        return Comparison(ledger)
    prefix = f"{data_dir}/"
    lost, foreign, unreadable, unledgered = [], [], [], []
    for part, entry in sorted(ledger.entries.items()):
        if not part.startswith(prefix):
            continue
        if part not in files:
            lost.append((part, f"missing; committed with {entry.rows:,} rows"))
            continue
        try:
            size = os.stat(files[part]).st_size
        except OSError as exc:
            lost.append((part, f"cannot be read: {exc.strerror}"))
            continue
        if size != entry.bytes:
            lost.append((part, f"changed: {entry.bytes:,} bytes committed, {size:,} now"))
    for part in sorted(set(files) - set(ledger.entries)):
        try:
            owner = part_run_id(pq.read_schema(files[part]))
        except (OSError, pa.ArrowException) as exc:
            unreadable.append((part, " ".join(str(exc).split())))
            continue
        if owner == run_id:
            unledgered.append(part)
        elif owner is None:
            foreign.append((part, f"it carries no run identity; this run is {run_id}"))
        else:
            foreign.append((part, f"written by run {owner}, not this run {run_id}"))
    return Comparison(ledger, tuple(lost), tuple(foreign), tuple(unreadable), tuple(unledgered))

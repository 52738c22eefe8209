"""Checking the key columns of a grasp database: duplicates, rows outside the plan, completeness.

:func:`check_keys` takes the (object, gripper, preshape, context, hypothesis_id) columns of every
stored row and the run's plan (``run.json``'s ``"plan"``) and counts the keys stored more than
once, the rows the plan does not hold and the planned trials present, with a few examples of
each and the row positions involved. It works on integer codes with numpy, O(rows log rows), so
the readers run it on every read. It knows nothing of files: reading part files and naming the
files that hold a problem is :mod:`grasplens.database.verify`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc

from grasplens.database.schema import KEY_COLUMNS
from grasplens.database.verify_report import MAX_EXAMPLES

__all__ = ["KeyFindings", "check_keys"]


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


def _outside_mask(
    keys: pa.Table, plan: Mapping[str, Any], planned: np.ndarray | None
) -> np.ndarray:
    """(rows,) bool: rows whose key is not a planned one."""

    def not_in(
        column: str, values: Sequence[Any] | np.ndarray, typ: pa.DataType
    ) -> pa.ChunkedArray:
        return pc.invert(pc.is_in(keys.column(column), value_set=pa.array(values, type=typ)))

    hid = keys.column("hypothesis_id")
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


def _outside_examples(
    keys: pa.Table, mask: np.ndarray, plan: Mapping[str, Any], planned: np.ndarray | None
) -> list[str]:
    """One phrase per outside (object, gripper, preshape, context) group, most rows first."""
    outside = keys.filter(pa.array(mask))
    groups = outside.group_by(list(KEY_COLUMNS[:4])).aggregate(
        [("hypothesis_id", "count"), ("hypothesis_id", "min"), ("hypothesis_id", "max")]
    )
    rows = sorted(groups.to_pylist(), key=lambda r: -r["hypothesis_id_count"])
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
    keys: pa.Table, counted: np.ndarray, plan: Mapping[str, Any], n: int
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
    duplicate_keys, positions = len(firsts), np.zeros(0, dtype=np.int64)
    examples: tuple[tuple[str, str, str, str, int], ...] = ()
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
    ids = _planned_ids(plan)  # once: np.unique of a neighbourhood run's ids is not free
    n_ids = int(plan["hypotheses"]) if ids is None else len(ids)
    outside = _outside_mask(keys, plan, ids) if n else np.zeros(0, dtype=bool)
    outside_rows = int(np.count_nonzero(outside))
    counted = ~outside & ~repeat  # each planned key once
    complete_rows = int(np.count_nonzero(counted))
    planned = len(plan["objects"]) * len(plan["preshapes"]) * len(plan["contexts"])
    planned *= n_ids
    missing: tuple[str, ...] = ()
    if detail and complete_rows < planned:
        missing = _missing_examples(keys, counted, plan, n_ids)
    return KeyFindings(
        rows=n,
        duplicate_rows=duplicate_rows,
        duplicate_keys=duplicate_keys,
        duplicate_examples=examples,
        duplicate_positions=positions,
        outside_rows=outside_rows,
        outside_examples=tuple(_outside_examples(keys, outside, plan, ids)) if outside_rows else (),
        outside_positions=np.flatnonzero(outside),
        planned=planned,
        complete_rows=complete_rows,
        missing_examples=missing,
    )

"""The context-transfer paper's result tables (2: success rates, 3: confusion matrices, 4: MCC)
and their renderers.

The builders turn a trials DataFrame into pandas DataFrames laid out like the paper: rows are
object x context, columns are gripper x preshape. Each frame carries its kind in
``frame.attrs["table"]`` so that one set of renderers (:func:`to_markdown`, :func:`to_text`,
:func:`to_csv`, :func:`to_json_dict`) formats it: percentages with one decimal, MCC and
TP/(TP+FP) with two, undefined values as ``n/a`` (null in JSON, empty in CSV). The numbers come from
:mod:`grasplens.analysis.transfer`; this module only arranges and prints them.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterable, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from grasplens._files import write_atomic
from grasplens._numbers import UNDEFINED
from grasplens.analysis.transfer import (
    GROUP_COLUMNS,
    PAPER_SHORT,
    _check_columns,
    _check_trials,
    transfer_table,
)
from grasplens.errors import AnalysisError
from grasplens.outcomes import COLLISION_OUTCOMES

if TYPE_CHECKING:
    import pandas as pd

__all__ = [
    "TABLE_KINDS",
    "TRANSFER_TABLES",
    "confusion_table",
    "mcc_table",
    "precision_table",
    "success_table",
    "to_csv",
    "to_json_dict",
    "to_markdown",
    "to_text",
    "TRANSFER_LONG_COLUMNS",
    "transfer_long_table",
    "transfer_tables",
]

#: The ``kind`` of :func:`to_markdown` that prints a flat frame as it is.
FLAT = "flat"

#: Row labels of one Table 3 cell (the target's outcome) and its column labels (the source's).
CELL_ROWS: tuple[str, ...] = ("target success", "target failure")
CELL_COLUMNS: tuple[str, ...] = ("source success", "source failure")
#: Sub-columns of Table 2.
RATE_COLUMNS: tuple[str, ...] = ("without collisions", "with collisions")


def _is_undefined(value: Any) -> bool:
    """None, NaN and pandas.NA: the values printed as :data:`UNDEFINED` and written as JSON null."""
    import pandas as pd

    return value is None or bool(pd.isna(value))


def _fmt(spec: str, suffix: str = "") -> Callable[[Any], str]:
    def fmt(value: Any) -> str:
        return UNDEFINED if _is_undefined(value) else f"{value:{spec}}{suffix}"

    return fmt


#: kind -> (title, cell formatter). The kind is read from ``frame.attrs["table"]``.
TABLE_KINDS: dict[str, tuple[str, Callable[[Any], str]]] = {
    "success": (
        f"Success percentages of the simulated outcomes ({PAPER_SHORT}, Table 2)",
        _fmt(".1f", "%"),
    ),
    "confusion": (
        "Confusion matrices, rows target success/failure, columns source success/failure "
        f"({PAPER_SHORT}, Table 3)",
        _fmt("d"),
    ),
    "mcc": (
        f"Matthews correlation coefficient of each confusion matrix ({PAPER_SHORT}, Table 4)",
        _fmt(".2f"),
    ),
    "precision": ("TP/(TP+FP): chance a source success also succeeds in the target", _fmt(".2f")),
}


def _tag(frame: pd.DataFrame, kind: str, source: str | None) -> pd.DataFrame:
    frame.attrs["table"] = kind
    frame.attrs["title"] = TABLE_KINDS[kind][0]
    if source is not None:
        frame.attrs["source"] = source
    return frame


def _context_order(contexts: Sequence[str], source: str | None) -> list[str]:
    rest = sorted(c for c in contexts if c != source)
    return ([source] if source is not None and source in contexts else []) + rest


def success_table(df: pd.DataFrame, source: str | None = None) -> pd.DataFrame:
    """Seed 001's Table 2: success percentages per object, context and gripper/preshape.

    "without collisions" = successes / trials that were simulated (neither ``collision`` nor
    ``object_collision``); "with collisions" = successes / all trials, colliding ones included
    (both colliding outcomes, as in the paper, whose free-float column can only have collisions
    with the object). Same definitions as :func:`grasplens.database.summary`. NaN (printed ``n/a``)
    when a denominator is zero. Percent, 0-100.

    Rows: (object, context), the ``source`` context first when given, the others sorted.
    Columns: (gripper, preshape, measure).
    """
    import pandas as pd

    if source is not None:
        _check_trials(df, source, [])
    else:
        _check_columns(df)
    fractions = _success_rates(df)
    rates = pd.DataFrame(
        {
            RATE_COLUMNS[0]: 100.0 * fractions["success_rate"],
            RATE_COLUMNS[1]: 100.0 * fractions["success_rate_all"],
        }
    )
    rates.columns.name = "measure"
    table = rates.unstack(["gripper", "preshape"])
    table.columns = table.columns.reorder_levels(["gripper", "preshape", "measure"])
    order = _context_order(df["context"].unique().tolist(), source)
    table = _order_rows(table, order)
    table = table.reindex(columns=_ordered_columns(table.columns, RATE_COLUMNS))
    return _tag(table.astype(float), "success", source)


def _success_rates(df: pd.DataFrame) -> pd.DataFrame:
    """Fractions 0-1 ``success_rate`` (of simulated trials) and ``success_rate_all`` (of all
    trials), indexed by (object, gripper, preshape, context); NaN where the denominator is 0."""
    import pandas as pd

    keys = [*GROUP_COLUMNS, "context"]
    ind = pd.DataFrame(
        {
            "n": 1,
            "n_collision": df["outcome"].isin(COLLISION_OUTCOMES).astype(np.int64),
            "n_success": (df["outcome"] == "success").astype(np.int64),
        },
        index=df.index,
    )
    counts = pd.concat([df[keys], ind], axis=1).groupby(keys, sort=True).sum()
    simulated = counts["n"] - counts["n_collision"]
    return pd.DataFrame(
        {
            "success_rate": counts["n_success"] / simulated.where(simulated > 0),
            "success_rate_all": counts["n_success"] / counts["n"].where(counts["n"] > 0),
        }
    )


def _order_rows(table: pd.DataFrame, contexts: list[str]) -> pd.DataFrame:
    import pandas as pd

    objects = sorted(table.index.get_level_values(0).unique().tolist())
    index = [(o, c) for o in objects for c in contexts if (o, c) in table.index]
    out = table.reindex(pd.MultiIndex.from_tuples(index, names=table.index.names))
    return out


def _ordered_columns(columns: pd.MultiIndex, last: Sequence[str]) -> pd.MultiIndex:
    import pandas as pd

    pairs = sorted({c[:-1] for c in columns})
    return pd.MultiIndex.from_tuples([(*p, m) for p in pairs for m in last], names=columns.names)


def confusion_table(
    df: pd.DataFrame,
    source: str,
    targets: Sequence[str] | None = None,
    *,
    sim_failure: str = "failure",
) -> pd.DataFrame:
    """Seed 001's Table 3: one 2 x 2 confusion matrix per object, target and gripper/preshape.

    Rows: (object, target, ``target success`` / ``target failure``); columns: (gripper, preshape,
    ``source success`` / ``source failure``), so each cell reads ``[[TP, FN], [FP, TN]]`` as in
    the paper. Integer counts (pandas ``Int64``; ``<NA>`` where a combination has no trials).
    Counting rules: :func:`grasplens.analysis.transfer.confusion`.
    """
    import pandas as pd

    flat = transfer_table(df, source, targets, sim_failure=sim_failure)
    layout = {
        (CELL_ROWS[0], CELL_COLUMNS[0]): "tp",
        (CELL_ROWS[0], CELL_COLUMNS[1]): "fn",
        (CELL_ROWS[1], CELL_COLUMNS[0]): "fp",
        (CELL_ROWS[1], CELL_COLUMNS[1]): "tn",
    }
    records = []
    for row in flat.itertuples(index=False):
        for (r, c), name in layout.items():
            records.append(
                (row.object, row.target, r, row.gripper, row.preshape, c, getattr(row, name))
            )
    long = pd.DataFrame(
        records,
        columns=[
            "object",
            "target",
            "outcome in target",
            "gripper",
            "preshape",
            "outcome in source",
            "count",
        ],
    )
    table = long.pivot_table(
        index=["object", "target", "outcome in target"],
        columns=["gripper", "preshape", "outcome in source"],
        values="count",
        aggfunc="sum",
        sort=True,
    )
    objects = sorted(flat["object"].unique().tolist())
    target_order = list(dict.fromkeys(flat["target"].tolist()))
    index = pd.MultiIndex.from_tuples(
        [
            (o, t, r)
            for o in objects
            for t in target_order
            for r in CELL_ROWS
            if (o, t, r) in table.index
        ],
        names=table.index.names,
    )
    table = table.reindex(index=index, columns=_ordered_columns(table.columns, CELL_COLUMNS))
    return _tag(table.astype("Int64"), "confusion", source)


def _per_cell(flat: pd.DataFrame, value: str, kind: str, source: str) -> pd.DataFrame:
    import pandas as pd

    table = flat.pivot_table(
        index=["object", "target"],
        columns=["gripper", "preshape"],
        values=value,
        aggfunc="first",
        dropna=False,
        sort=True,
    )
    # dropna=False keeps undefined cells but builds every gripper x preshape; keep the real ones.
    observed = sorted(set(zip(flat["gripper"], flat["preshape"], strict=True)))
    table = table.reindex(columns=pd.MultiIndex.from_tuples(observed, names=table.columns.names))
    target_order = list(dict.fromkeys(flat["target"].tolist()))
    table = _order_rows(table, target_order)
    return _tag(table.astype(float), kind, source)


def mcc_table(
    df: pd.DataFrame,
    source: str,
    targets: Sequence[str] | None = None,
    *,
    sim_failure: str = "failure",
) -> pd.DataFrame:
    """Seed 001's Table 4: MCC per (object, target) row and (gripper, preshape) column.

    Float; NaN where the MCC is undefined (printed ``n/a``, null in JSON).
    """
    flat = transfer_table(df, source, targets, sim_failure=sim_failure)
    return _per_cell(flat, "mcc", "mcc", source)


def precision_table(
    df: pd.DataFrame,
    source: str,
    targets: Sequence[str] | None = None,
    *,
    sim_failure: str = "failure",
) -> pd.DataFrame:
    """TP/(TP+FP) laid out like :func:`mcc_table` (seed 001, §7's "less than 20%")."""
    flat = transfer_table(df, source, targets, sim_failure=sim_failure)
    return _per_cell(flat, "precision", "precision", source)


# --- renderers -------------------------------------------------------------------------------


def _kind(frame: pd.DataFrame, kind: str | None) -> str:
    kind = frame.attrs.get("table") if kind is None else kind
    if kind not in TABLE_KINDS:
        raise AnalysisError(
            f"table kind {kind!r} unknown; expected one of {sorted(TABLE_KINDS)} (build the "
            "frame with success_table/confusion_table/mcc_table/precision_table or pass kind=)"
        )
    return kind


def _label(value: Any) -> str:
    return " / ".join(map(str, value)) if isinstance(value, tuple) else str(value)


def _grid(frame: pd.DataFrame, kind: str | None) -> tuple[list[str], list[list[str]]]:
    """Header and body strings: one leading column per row-index level, then the data columns."""
    fmt = TABLE_KINDS[_kind(frame, kind)][1]
    row_names = [str(n) if n is not None else "" for n in frame.index.names]
    header = row_names + [_label(c) for c in frame.columns]
    body = []
    previous: tuple[Any, ...] = ()
    for key, values in zip(frame.index, frame.itertuples(index=False), strict=True):
        key = key if isinstance(key, tuple) else (key,)
        # Repeat a row label only when it changes, as the paper's grouped rows do.
        shown = (
            ["" if previous[: i + 1] == key[: i + 1] else str(k) for i, k in enumerate(key)]
            if previous
            else [str(k) for k in key]
        )
        previous = key
        body.append(shown + [fmt(v) for v in values])
    return header, body


def to_markdown(frame: pd.DataFrame, *, kind: str | None = None, title: bool = True) -> str:
    """A GitHub-flavoured Markdown table of a frame from this module (no tabulate needed).

    ``kind="flat"`` prints any flat frame as it is instead: one header row of its column names,
    one row per frame row with each value as ``str(value)`` (format numbers first), the index
    left out, no title. In every kind a ``|`` inside a cell is escaped as ``\\|``.
    """
    if kind == FLAT:
        return _flat_markdown(frame)
    header, body = _grid(frame, kind)
    n_keys = frame.index.nlevels

    def line(cells: list[str]) -> str:
        return "| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |"

    align = ["---"] * n_keys + ["---:"] * (len(header) - n_keys)
    lines = [line(header), line(align), *(line(r) for r in body)]
    if title:
        lines.insert(0, f"**{frame.attrs.get('title', TABLE_KINDS[_kind(frame, kind)][0])}**\n")
    return "\n".join(lines) + "\n"


def _flat_markdown(frame: pd.DataFrame) -> str:
    def line(cells: Iterable[Any]) -> str:
        return "| " + " | ".join(str(c).replace("|", "\\|") for c in cells) + " |"

    lines = [line(frame.columns), "|" + "---|" * len(frame.columns)]
    lines += [line(row) for row in frame.itertuples(index=False)]
    return "\n".join(lines) + "\n"


def to_text(frame: pd.DataFrame, *, kind: str | None = None, title: bool = True) -> str:
    """A fixed-width table for a terminal: labels left-aligned, numbers right-aligned."""
    header, body = _grid(frame, kind)
    n_keys = frame.index.nlevels
    widths = [max(len(r[i]) for r in [header, *body]) for i in range(len(header))]

    def line(cells: list[str]) -> str:
        return "  ".join(
            c.ljust(w) if i < n_keys else c.rjust(w)
            for i, (c, w) in enumerate(zip(cells, widths, strict=True))
        ).rstrip()

    rule = "  ".join("-" * w for w in widths)
    lines = [line(header), rule, *(line(r) for r in body)]
    if title:
        lines.insert(0, frame.attrs.get("title", TABLE_KINDS[_kind(frame, kind)][0]))
    return "\n".join(lines) + "\n"


def to_csv(
    frame: pd.DataFrame, path: str | os.PathLike[str] | None = None, *, kind: str | None = None
) -> str:
    """CSV of the unrounded values, one column per data column (labels joined by `` / ``).

    Undefined values are empty fields, so the file reads back as numbers (NaN). Returns the text;
    also writes it to ``path`` when given.
    """
    _kind(frame, kind)
    flat = frame.copy()
    flat.columns = [_label(c) for c in frame.columns]
    text = flat.reset_index().to_csv(index=False, na_rep="", lineterminator="\n")
    if path is not None:
        write_atomic(path, text)
    return text


def _plain(value: Any) -> Any:
    if _is_undefined(value):
        return None
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.floating):
        return float(value)
    return value


def to_json_dict(frame: pd.DataFrame, *, kind: str | None = None) -> dict[str, Any]:
    """A JSON-ready dict: the table's kind, title, label names and one record per cell.

    ``{"table": "mcc", "title": ..., "source": ..., "row_names": [...], "column_names": [...],
    "cells": [{"object": ..., "target": ..., "gripper": ..., "preshape": ..., "value": 0.13},
    ...]}``. Values are the unrounded numbers behind the text tables; undefined ones are ``None``
    (JSON null), never 0.
    """
    kind = _kind(frame, kind)
    row_names = [str(n) for n in frame.index.names]
    column_names = [str(n) for n in frame.columns.names]
    cells = []
    for key, values in zip(frame.index, frame.itertuples(index=False), strict=True):
        key = key if isinstance(key, tuple) else (key,)
        for col, value in zip(frame.columns, values, strict=True):
            col = col if isinstance(col, tuple) else (col,)
            record = dict(zip(row_names, map(str, key), strict=True))
            record.update(zip(column_names, map(str, col), strict=True))
            record["value"] = _plain(value)
            cells.append(record)
    return {
        "table": kind,
        "title": frame.attrs.get("title", TABLE_KINDS[kind][0]),
        "source": frame.attrs.get("source"),
        "row_names": row_names,
        "column_names": column_names,
        "cells": cells,
    }


#: The tables of ``grasplens transfer``, in the order they are printed.
TRANSFER_TABLES: tuple[str, ...] = ("success", "confusion", "mcc", "precision")


def transfer_tables(
    df: pd.DataFrame, source: str, targets: Sequence[str] | None = None
) -> dict[str, pd.DataFrame]:
    """Seed 001's Tables 2, 3 and 4 and the TP/(TP+FP) table for ``source`` against the
    ``targets`` (default: every other context), keyed as :data:`TRANSFER_TABLES`."""
    return {
        "success": success_table(df, source),
        "confusion": confusion_table(df, source, targets),
        "mcc": mcc_table(df, source, targets),
        "precision": precision_table(df, source, targets),
    }


#: The columns of :func:`transfer_long_table`, in order (``grasplens transfer --csv``).
TRANSFER_LONG_COLUMNS: tuple[str, ...] = (
    "source",
    "target",
    "gripper",
    "preshape",
    "object",
    "tp",
    "fn",
    "fp",
    "tn",
    "n_dropped",
    "n_sim_failure",
    "n_unpaired",
    "mcc",
    "precision",
    "source_success_rate",
    "source_success_rate_all",
    "target_success_rate",
    "target_success_rate_all",
)


def transfer_long_table(
    df: pd.DataFrame,
    source: str,
    targets: Sequence[str] | None = None,
    *,
    sim_failure: str = "failure",
) -> pd.DataFrame:
    """Tables 2, 3 and 4 and TP/(TP+FP) as one tidy frame: one row per (source, target,
    gripper, preshape, object), the columns :data:`TRANSFER_LONG_COLUMNS`.

    ``tp, fn, fp, tn``: the confusion counts (target success/failure x source success/failure)
    of the hypotheses simulated in both contexts; ``n_dropped``: hypotheses colliding in
    either; ``n_sim_failure``: pairs with a simulation failure (counted as failures unless
    ``sim_failure="drop"``); ``n_unpaired``: hypotheses stored in one context only. ``mcc`` and
    ``precision`` (TP/(TP+FP)) are NaN where undefined (an empty CSV field). The success rates are
    fractions 0-1 of each context's own trials (Table 2): ``*_success_rate`` of the simulated
    trials, ``*_success_rate_all`` of all, colliding ones included.
    """
    flat = transfer_table(df, source, targets, sim_failure=sim_failure)
    rates = _success_rates(df)
    for side in ("source", "target"):
        named = rates.rename(columns=lambda c, side=side: f"{side}_{c}")
        named.index = named.index.set_names([*GROUP_COLUMNS, side])
        flat = flat.merge(named.reset_index(), on=[*GROUP_COLUMNS, side], how="left")
    return flat.loc[:, list(TRANSFER_LONG_COLUMNS)].reset_index(drop=True)

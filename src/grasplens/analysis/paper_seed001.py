"""The context-transfer paper's printed results, typed in as reference data, and how our tables
line up with them.

The numbers are those of "Context transferability of simulated grasp databases" (short name
"Context transfer of grasp databases": :data:`grasplens.analysis.transfer.PAPER_SHORT`; the
transfer of grasp affordances from a free-floating context to objects on a table; the project's
notes call it seed 001):
Table 2 (success percentages, §6), Table 3 (confusion matrices, §6-7; each cell laid out as in
Table 1, ``[[TP, FN], [FP, TN]]``: rows the table context's success / failure, columns the
floating context's success / failure) and Table 4 (the MCC of each Table 3 matrix, eq. 1), every
cell exactly as printed; a ``-`` of the paper is ``None``. They are *the paper's* results
(RobWork simulations of the KIT objects "corny", "cup" and "tomato" with the Schunk PG 70 and
SDH-2), not ours: a reader compares against them, nothing computes with them as if they were
measured here.

:func:`paper_cells` and :func:`our_cells` give both sides as tidy frames with the same keys;
:func:`compare` joins them cell by cell (ours - paper), :func:`side_by_side` lays a comparison out
like the paper's tables, and :data:`PATTERNS` are the paper's qualitative findings, each a test
that can be run on the paper's numbers and on ours. Not for running simulations (see
:mod:`grasplens.reproduce`) or rendering reports.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from grasplens.analysis.transfer import PAPER_SHORT, PAPER_TITLE
from grasplens.errors import AnalysisError

if TYPE_CHECKING:
    import pandas as pd

__all__ = [
    "CELLS",
    "COLUMNS",
    "CONTEXTS",
    "GRIPPER_LABELS",
    "MEASURES",
    "OBJECTS",
    "PATTERNS",
    "PAPER",
    "TABLE2",
    "TABLE3",
    "TABLE4",
    "TABLE_CONTEXTS",
    "Pattern",
    "column_label",
    "compare",
    "our_cells",
    "paper_cells",
    "pattern_table",
    "side_by_side",
]

#: Where the numbers come from.
PAPER = (
    f'"{PAPER_TITLE}" ({PAPER_SHORT}): grasp affordances of the KIT objects corny, cup and '
    "tomato with the Schunk PG 70 and SDH-2, simulated free-floating and on a table; Tables 2, 3 "
    "and 4"
)

#: The paper's objects, contexts (Table 2's rows) and table contexts (Tables 3 and 4's rows).
OBJECTS: tuple[str, ...] = ("corny", "cup", "tomato")
CONTEXTS: tuple[str, ...] = ("float", "side", "upright")
TABLE_CONTEXTS: tuple[str, ...] = ("side", "upright")

#: The major columns of every table, left to right: (gripper, preshape) as the paper labels them.
COLUMNS: tuple[tuple[str, str], ...] = (
    ("SDH-2", "cpar"),
    ("SDH-2", "cparsmall"),
    ("SDH-2", "cball"),
    ("SDH-2", "ccyl"),
    ("PG 70", "c0"),
)
#: Our gripper names -> the paper's labels (our preshape names are the paper's).
GRIPPER_LABELS: dict[str, str] = {"sdh": "SDH-2", "parallel_jaw": "PG 70"}


def column_label(gripper: str, preshape: str) -> str:
    """How a column of the paper's tables is headed: ``"SDH-2 cpar"``, and ``"PG 70"`` for the
    PG 70, whose one preshape (the paper's ``c0``, the jaw fully open) needs no name."""
    return gripper if (gripper, preshape) == ("PG 70", "c0") else f"{gripper} {preshape}"


#: Table 2's two sub-columns, the names :func:`grasplens.analysis.success_table` uses.
MEASURES: tuple[str, ...] = ("without collisions", "with collisions")
#: Table 3's four cells, in the order they are printed (``[[TP, FN], [FP, TN]]`` read by rows).
CELLS: tuple[str, ...] = ("TP", "FN", "FP", "TN")

# fmt: off
#: Table 2: success percentages (0-100). Per row, the ten printed numbers left to right: for each
#: of :data:`COLUMNS`, "without collisions" (successes / non-colliding grasps) then "with
#: collisions" (successes / all grasps).
TABLE2: dict[tuple[str, str], tuple[float, ...]] = {
    ("corny", "float"):    (43.1, 25.0, 45.5, 5.2, 70.3, 38.0, 52.9, 28.0, 12.3, 0.7),
    ("corny", "side"):     (5.8, 0.4, 0.0, 0.0, 5.8, 0.2, 5.3, 0.3, 0.1, 0.0),
    ("corny", "upright"):  (42.1, 7.2, 41.5, 1.9, 70.9, 9.3, 51.9, 8.9, 14.4, 0.4),
    ("cup", "float"):      (54.5, 42.6, 47.7, 6.0, 79.8, 61.1, 61.7, 45.7, 41.5, 3.7),
    ("cup", "side"):       (47.0, 5.8, 48.4, 1.7, 72.5, 5.4, 47.3, 6.0, 44.0, 1.6),
    ("cup", "upright"):    (45.0, 4.7, 65.4, 2.3, 81.9, 4.9, 47.7, 4.9, 70.4, 3.5),
    ("tomato", "float"):   (48.5, 24.9, 30.4, 5.5, 84.9, 72.0, 72.3, 59.9, 3.8, 0.3),
    ("tomato", "side"):    (22.7, 2.3, 10.9, 0.3, 34.4, 1.9, 32.8, 3.4, 2.4, 0.1),
    ("tomato", "upright"): (43.4, 6.6, 23.1, 1.4, 75.3, 7.5, 63.1, 10.4, 17.2, 0.6),
}

#: Table 3: per row, one printed cell per :data:`COLUMNS` entry, as printed:
#: ``((TP, FN), (FP, TN))`` - rows success / failure in the table context, columns success /
#: failure in the floating one. Grasps colliding in either context are left out (§5.3).
TABLE3: dict[tuple[str, str], tuple[tuple[tuple[int, int], tuple[int, int]], ...]] = {
    ("corny", "side"): (
        ((159, 221), (933, 5298)), ((0, 0), (1, 1495)), ((74, 113), (539, 2507)),
        ((97, 222), (721, 4991)), ((0, 1), (0, 1499)),
    ),
    ("corny", "upright"): (
        ((6271, 861), (1660, 8183)), ((1777, 100), (284, 2379)), ((8586, 761), (1127, 2712)),
        ((6296, 830), (1587, 5017)), ((327, 46), (34, 2182)),
    ),
    ("cup", "side"): (
        ((4876, 916), (1903, 4621)), ((1548, 126), (241, 1546)), ((1459, 407), (303, 406)),
        ((893, 314), (474, 871)), ((1568, 81), (175, 1924)),
    ),
    ("cup", "upright"): (
        ((3483, 1219), (1683, 4059)), ((2093, 207), (155, 1061)), ((1574, 657), (195, 297)),
        ((917, 540), (449, 1146)), ((3119, 396), (78, 1399)),
    ),
    ("tomato", "side"): (
        ((1019, 228), (1310, 2923)), ((246, 31), (214, 2045)), ((445, 112), (570, 494)),
        ((1063, 278), (1212, 1531)), ((30, 35), (43, 2568)),
    ),
    ("tomato", "upright"): (
        ((1518, 119), (538, 1591)), ((547, 82), (219, 1874)), ((2167, 91), (261, 477)),
        ((2019, 112), (607, 602)), ((113, 434), (53, 2584)),
    ),
}

#: Table 4: the MCC of each Table 3 matrix, two decimals as printed; None where the paper
#: prints "-" (the MCC is undefined: a row or column of the matrix is empty).
TABLE4: dict[tuple[str, str], tuple[float | None, ...]] = {
    ("corny", "side"):     (0.17, None, 0.13, 0.12, None),
    ("corny", "upright"):  (0.70, 0.83, 0.64, 0.65, 0.87),
    ("cup", "side"):       (0.55, 0.79, 0.34, 0.39, 0.86),
    ("cup", "upright"):    (0.45, 0.78, 0.25, 0.35, 0.79),
    ("tomato", "side"):    (0.43, 0.64, 0.26, 0.33, 0.42),
    ("tomato", "upright"): (0.67, 0.72, 0.67, 0.52, 0.32),
}
# fmt: on

#: The tables of a comparison, in the paper's order, and the keys of each one's cells.
TABLES: dict[str, tuple[str, ...]] = {
    "table2": ("object", "context", "gripper", "preshape", "measure"),
    "table3": ("object", "context", "gripper", "preshape", "cell"),
    "table4": ("object", "context", "gripper", "preshape"),
}


def paper_cells() -> dict[str, pd.DataFrame]:
    """The paper's Tables 2-4 as tidy frames, keyed ``"table2"``, ``"table3"``, ``"table4"``.

    One row per printed number, in the paper's order, with the key columns of :data:`TABLES`
    (gripper and preshape as the paper labels them) and ``value`` (float; NaN for a ``-``).
    Table 3's frame also has ``share``: the cell's count / its matrix's total (0-1).
    """
    import pandas as pd

    rows2 = [
        (obj, ctx, gripper, preshape, measure, values[2 * i + j])
        for (obj, ctx), values in TABLE2.items()
        for i, (gripper, preshape) in enumerate(COLUMNS)
        for j, measure in enumerate(MEASURES)
    ]
    rows3 = []
    for (obj, ctx), cells in TABLE3.items():
        for (gripper, preshape), ((tp, fn), (fp, tn)) in zip(COLUMNS, cells, strict=True):
            total = tp + fn + fp + tn
            for name, count in zip(CELLS, (tp, fn, fp, tn), strict=True):
                rows3.append((obj, ctx, gripper, preshape, name, count, count / total))
    rows4 = [
        (obj, ctx, gripper, preshape, np.nan if value is None else value)
        for (obj, ctx), values in TABLE4.items()
        for (gripper, preshape), value in zip(COLUMNS, values, strict=True)
    ]
    return {
        "table2": pd.DataFrame(rows2, columns=[*TABLES["table2"], "value"]),
        "table3": pd.DataFrame(rows3, columns=[*TABLES["table3"], "value", "share"]),
        "table4": pd.DataFrame(rows4, columns=[*TABLES["table4"], "value"]),
    }


def our_cells(tables: Mapping[str, pd.DataFrame]) -> dict[str, pd.DataFrame]:
    """Our tables in the tidy form of :func:`paper_cells`.

    tables : :func:`grasplens.analysis.transfer_tables` of trials whose objects are named as the
        paper's (``corny``, ...) and whose contexts are ``float``, ``side`` and ``upright``, with
        ``float`` the source; keys ``"success"``, ``"confusion"``, ``"mcc"``. Our gripper names
        become the paper's labels (:data:`GRIPPER_LABELS`); other grippers keep their names.

    Raises
    ------
    AnalysisError
        A table is missing.
    """
    import pandas as pd

    from grasplens.analysis.tables import CELL_COLUMNS, CELL_ROWS, to_json_dict

    missing = [k for k in ("success", "confusion", "mcc") if k not in tables]
    if missing:
        raise AnalysisError(
            f"tables {missing} missing; expected what grasplens.analysis.transfer_tables returns"
        )

    def records(kind: str) -> pd.DataFrame:
        cells = pd.DataFrame(to_json_dict(tables[kind])["cells"])
        if cells.empty:
            return cells
        cells["gripper"] = cells["gripper"].map(lambda g: GRIPPER_LABELS.get(g, g))
        cells["value"] = pd.to_numeric(cells["value"].astype(object), errors="coerce")
        return cells.rename(columns={"target": "context"})

    cell_name = {
        (CELL_ROWS[0], CELL_COLUMNS[0]): "TP",
        (CELL_ROWS[0], CELL_COLUMNS[1]): "FN",
        (CELL_ROWS[1], CELL_COLUMNS[0]): "FP",
        (CELL_ROWS[1], CELL_COLUMNS[1]): "TN",
    }
    table3 = records("confusion")
    if not table3.empty:
        pairs = zip(table3["outcome in target"], table3["outcome in source"], strict=True)
        table3["cell"] = [cell_name[p] for p in pairs]
        matrix = ["object", "context", "gripper", "preshape"]
        total = table3.groupby(matrix)["value"].transform("sum")
        table3["share"] = table3["value"] / total.where(total > 0)
    empty = {k: pd.DataFrame(columns=[*v, "value"]) for k, v in TABLES.items()}
    table2, table4 = records("success"), records("mcc")
    out = {
        "table2": table2 if not table2.empty else empty["table2"],
        "table3": table3 if not table3.empty else empty["table3"].assign(share=[]),
        "table4": table4 if not table4.empty else empty["table4"],
    }
    return {
        k: frame[[*TABLES[k], "value", *(["share"] if k == "table3" else [])]]
        for k, frame in out.items()
    }


def compare(ours: Mapping[str, pd.DataFrame]) -> dict[str, pd.DataFrame]:
    """Every cell of the paper's Tables 2-4 beside ours: ``paper``, ``ours``, ``difference``.

    ours : :func:`our_cells`.

    Returns one frame per table (``"table2"`` ...), one row per printed number in the paper's
    order, with the key columns of :data:`TABLES`, ``paper``, ``ours`` and ``difference`` = ours
    - paper (percentage points in Table 2, counts in Table 3, MCC in Table 4). ``ours`` is NaN
    where we have no such cell (an object not simulated) or it is undefined, and then so is the
    difference. Table 3 also has ``paper_share``, ``our_share`` (the cell / its matrix's total,
    0-1; counts of runs of different sizes compare through these) and ``share_difference``.
    """
    paper = paper_cells()
    result = {}
    for name, keys in TABLES.items():
        theirs = paper[name].rename(columns={"value": "paper", "share": "paper_share"})
        mine = ours[name].rename(columns={"value": "ours", "share": "our_share"})
        joined = theirs.merge(mine, on=list(keys), how="left", validate="one_to_one")
        joined["ours"] = joined["ours"].astype(float)
        joined["difference"] = joined["ours"] - joined["paper"]
        if name == "table3":
            joined["our_share"] = joined["our_share"].astype(float)
            joined["share_difference"] = joined["our_share"] - joined["paper_share"]
            joined = joined[
                [*keys, "paper", "ours", "difference", "paper_share", "our_share",
                 "share_difference"]
            ]  # fmt: skip
        result[name] = joined.reset_index(drop=True)
    return result


def side_by_side(
    comparison: pd.DataFrame, values: tuple[str, ...] = ("paper", "ours", "difference")
) -> pd.DataFrame:
    """A comparison frame laid out like the paper's table: rows (object, context[, measure or
    cell]) in the paper's order, columns (:func:`column_label`: ``"SDH-2 cpar"`` ...,
    ``"PG 70"``; one of ``values``)."""
    import pandas as pd

    keys = [c for c in ("object", "context", "measure", "cell") if c in comparison.columns]
    columns = [
        column_label(g, p)
        for g, p in zip(comparison["gripper"], comparison["preshape"], strict=True)
    ]
    labelled = comparison.assign(column=columns)
    wide = labelled.pivot_table(
        index=keys, columns="column", values=list(values), aggfunc="first", dropna=False,
        sort=False,
    )  # fmt: skip
    wide = wide.swaplevel(0, 1, axis=1)
    order = [column_label(g, p) for g, p in COLUMNS]
    wide = wide.reindex(columns=pd.MultiIndex.from_product([order, list(values)]))
    rows = list(dict.fromkeys(map(tuple, comparison[keys].itertuples(index=False, name=None))))
    return wide.reindex(pd.MultiIndex.from_tuples(rows, names=keys))


# --- the paper's findings ---------------------------------------------------------------------


@dataclass(frozen=True)
class Pattern:
    """One of the paper's qualitative findings, as a test of a set of Tables 2-4.

    name : short label.
    claim : what the paper says, in words.
    test : takes the tidy tables (``{"table2": frame, ...}`` with the keys of :data:`TABLES` and a
        ``value`` column) and returns (holds, evidence): ``holds`` None when the tables lack the
        cells to decide; ``evidence`` a short sentence of the numbers behind it.
    """

    name: str
    claim: str
    test: Callable[[Mapping[str, pd.DataFrame]], tuple[bool | None, str]]


def _values(frame: pd.DataFrame, **where: str) -> pd.DataFrame:
    mask = np.ones(len(frame), dtype=bool)
    for key, value in where.items():
        mask &= (frame[key] == value).to_numpy()
    return frame[mask]


def _wide2(tables: Mapping[str, pd.DataFrame], measure: str) -> pd.DataFrame:
    """Table 2's ``measure`` as rows (object, gripper, preshape), columns float/side/upright."""
    frame = _values(tables["table2"], measure=measure)
    return frame.pivot_table(
        index=["object", "gripper", "preshape"], columns="context", values="value",
        aggfunc="first",
    ).reindex(columns=list(CONTEXTS))  # fmt: skip


def _table_cuts_success(tables: Mapping[str, pd.DataFrame]) -> tuple[bool | None, str]:
    wide = _wide2(tables, MEASURES[1]).dropna()
    # A column that never succeeds free-floating cannot be cut: it is left out and counted.
    never = int((wide["float"] <= 0).sum())
    wide = wide[wide["float"] > 0]
    if wide.empty:
        return None, "no Table 2 column with a success in float"
    lower = int(sum((wide[c] < wide["float"]).sum() for c in TABLE_CONTEXTS))
    total = 2 * len(wide)
    ratio = float((wide[list(TABLE_CONTEXTS)].mean(axis=1) / wide["float"]).median())
    evidence = (
        f"{lower} of {total} table cells below float (with collisions); median table/float "
        f"ratio {ratio:.2f}"
    )
    if never:
        evidence += f"; {never} columns without a float success left out"
    return lower >= 0.8 * total, evidence


def _cball_best(tables: Mapping[str, pd.DataFrame]) -> tuple[bool | None, str]:
    frame = _values(tables["table2"], measure=MEASURES[0]).dropna(subset=["value"])
    if frame.empty:
        return None, "no Table 2 cells"
    best = 0
    rows = 0
    for _, group in frame.groupby(["object", "context"], sort=False):
        cball = group.loc[group["preshape"] == "cball", "value"]
        if cball.empty or len(group) < 2:
            continue
        rows += 1
        best += bool(cball.iloc[0] >= group["value"].max() - 1e-9)
    if not rows:
        return None, "no cball cells"
    return best >= 0.8 * rows, f"cball highest (ties count) in {best} of {rows} rows"


def _pg70_tiny(tables: Mapping[str, pd.DataFrame]) -> tuple[bool | None, str]:
    frame = _values(tables["table2"], measure=MEASURES[1], gripper="PG 70").dropna(subset=["value"])
    if frame.empty:
        return None, "no PG 70 cells"
    top = float(frame["value"].max())
    return top < 5.0, f"PG 70 with collisions at most {top:.1f}% ({len(frame)} rows)"


def _mcc_moderate(tables: Mapping[str, pd.DataFrame]) -> tuple[bool | None, str]:
    values = tables["table4"]["value"].dropna()
    if values.empty:
        return None, "no defined MCC"
    median = float(values.median())
    evidence = (
        f"median {median:.2f}, range {float(values.min()):.2f} .. {float(values.max()):.2f} "
        f"({len(values)} defined)"
    )
    return 0.3 <= median <= 0.8 and float(values.max()) < 0.95, evidence


def _side_vs_upright(tables: Mapping[str, pd.DataFrame]) -> tuple[bool | None, str]:
    # The paper: objects that lie flat on their side (corny, tomato) transfer worse and succeed
    # less there than upright; the cup does not follow (its side pose is easy).
    mcc4 = tables["table4"].pivot_table(
        index=["object", "gripper", "preshape"], columns="context", values="value",
        aggfunc="first",
    ).reindex(columns=list(TABLE_CONTEXTS))  # fmt: skip
    rate = _wide2(tables, MEASURES[1])
    parts = []
    worse: dict[str, bool] = {}
    for obj in OBJECTS:
        m = mcc4.loc[obj].dropna() if obj in mcc4.index.get_level_values(0) else mcc4.iloc[:0]
        r = rate.loc[obj].dropna() if obj in rate.index.get_level_values(0) else rate.iloc[:0]
        if m.empty and r.empty:
            continue
        m_lower = int((m["side"] < m["upright"]).sum())
        r_lower = int((r["side"] < r["upright"]).sum())
        parts.append(f"{obj}: MCC {m_lower}/{len(m)}, success {r_lower}/{len(r)} side < upright")
        # A majority in each table that has cells (no defined MCC decides nothing).
        worse[obj] = all(low > len(x) / 2 for low, x in ((m_lower, m), (r_lower, r)) if len(x))
    decided = [worse[o] for o in ("corny", "tomato") if o in worse]
    if not decided:
        return None, "; ".join(parts) or "no side/upright cells of corny or tomato"
    return all(decided), "; ".join(parts)


#: The paper's findings the reproduction checks (seed 001 §6-7 and Tables 2-4).
PATTERNS: tuple[Pattern, ...] = (
    Pattern(
        "table contexts cut success",
        "the same grasps succeed far less often with the object on a table than free-floating "
        "(Fig. 7, Table 2); test: at least 80% of the table cells (with collisions) below float",
        _table_cuts_success,
    ),
    Pattern(
        "cball best without collisions",
        "of the grasp strategies, cball has the highest success among non-colliding grasps "
        "(Table 2); test: in at least 80% of the rows",
        _cball_best,
    ),
    Pattern(
        "PG 70 success with collisions tiny",
        "counting colliding grasps, the parallel gripper's success stays under 5% everywhere "
        "(Table 2, at most 3.7%)",
        _pg70_tiny,
    ),
    Pattern(
        "MCC float-table moderate",
        "free-floating outcomes predict table outcomes only moderately: MCC from about 0.1 to "
        "0.87 (Table 4, §7); test: median MCC in 0.3 .. 0.8 and none near 1",
        _mcc_moderate,
    ),
    Pattern(
        "side worse than upright (corny, tomato)",
        "lying on its side, corny and tomato both transfer worse (lower MCC) and succeed less "
        "than upright; the cup does not follow (Tables 2, 4); test: for corny and tomato most "
        "columns have side < upright in both",
        _side_vs_upright,
    ),
)


def pattern_table(comparison: Mapping[str, pd.DataFrame]) -> pd.DataFrame:
    """Each of :data:`PATTERNS` tested on the paper's numbers and on ours.

    comparison : :func:`compare`.

    Returns columns ``pattern``, ``claim``, ``paper_holds``, ``paper_evidence``, ``ours_holds``
    (True, False or None when our tables lack the cells), ``ours_evidence``.
    """
    import pandas as pd

    def tidy(column: str) -> dict[str, pd.DataFrame]:
        return {
            name: frame[list(TABLES[name])].assign(value=frame[column].to_numpy())
            for name, frame in comparison.items()
        }

    theirs, mine = tidy("paper"), tidy("ours")
    rows: list[dict[str, Any]] = []
    for pattern in PATTERNS:
        paper_holds, paper_evidence = pattern.test(theirs)
        ours_holds, ours_evidence = pattern.test(mine)
        rows.append(
            {
                "pattern": pattern.name,
                "claim": pattern.claim,
                "paper_holds": paper_holds,
                "paper_evidence": paper_evidence,
                "ours_holds": ours_holds,
                "ours_evidence": ours_evidence,
            }
        )
    return pd.DataFrame(rows)

"""Seed 001's Tables 3 and 4 as data, and trial tables built to reproduce them."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

#: (gripper, preshape) columns of the paper's tables, in its order.
COLUMNS = [
    ("sdh2", "cpar"),
    ("sdh2", "cparsmall"),
    ("sdh2", "cball"),
    ("sdh2", "ccyl"),
    ("pg70", "c0"),
]
#: Paper context names -> grasplens context names.
TARGETS = {"side": "table:0", "upright": "table:1"}

#: Table 3: (object, paper target) -> one "TP FN FP TN" per column (rows target success/failure,
#: columns source success/failure, i.e. [[TP, FN], [FP, TN]]).
TABLE3 = {
    ("corny", "side"): [
        "159 221 933 5298",
        "0 0 1 1495",
        "74 113 539 2507",
        "97 222 721 4991",
        "0 1 0 1499",
    ],
    ("corny", "upright"): [
        "6271 861 1660 8183",
        "1777 100 284 2379",
        "8586 761 1127 2712",
        "6296 830 1587 5017",
        "327 46 34 2182",
    ],
    ("cup", "side"): [
        "4876 916 1903 4621",
        "1548 126 241 1546",
        "1459 407 303 406",
        "893 314 474 871",
        "1568 81 175 1924",
    ],
    ("cup", "upright"): [
        "3483 1219 1683 4059",
        "2093 207 155 1061",
        "1574 657 195 297",
        "917 540 449 1146",
        "3119 396 78 1399",
    ],
    ("tomato", "side"): [
        "1019 228 1310 2923",
        "246 31 214 2045",
        "445 112 570 494",
        "1063 278 1212 1531",
        "30 35 43 2568",
    ],
    ("tomato", "upright"): [
        "1518 119 538 1591",
        "547 82 219 1874",
        "2167 91 261 477",
        "2019 112 607 602",
        "113 434 53 2584",
    ],
}

#: Table 4, printed values ("-" = undefined).
TABLE4 = {
    ("corny", "side"): "0.17 - 0.13 0.12 -",
    ("corny", "upright"): "0.70 0.83 0.64 0.65 0.87",
    ("cup", "side"): "0.55 0.79 0.34 0.39 0.86",
    ("cup", "upright"): "0.45 0.78 0.25 0.35 0.79",
    ("tomato", "side"): "0.43 0.64 0.26 0.33 0.42",
    ("tomato", "upright"): "0.67 0.72 0.67 0.52 0.32",
}


def cells():
    """(object, paper target, gripper, preshape, (tp, fn, fp, tn)) for every Table 3 cell."""
    for (obj, target), row in TABLE3.items():
        for (gripper, preshape), text in zip(COLUMNS, row, strict=True):
            yield obj, target, gripper, preshape, tuple(int(v) for v in text.split())


def build_trials(counts, *, source="free_float", rng_seed=0):
    """Trials whose transfer from ``source`` gives exactly ``counts``.

    counts : {(object, gripper, preshape, target context): (tp, fn, fp, tn)}.
    Each target gets its own block of hypothesis ids; in every other target context that block
    is a table ``collision`` (so it must be dropped there). Failures mix ``failure_missed``,
    ``failure_dropped`` and ``sim_failure`` (all failures by default).
    """
    rng = np.random.default_rng(rng_seed)
    failures = np.array(["failure_missed", "failure_dropped", "sim_failure"])
    targets = sorted({k[3] for k in counts})
    rows = {c: [] for c in ("object", "gripper", "preshape", "context", "hypothesis_id", "outcome")}

    def add(obj, gripper, preshape, context, ids, outcomes):
        n = len(ids)
        rows["object"] += [obj] * n
        rows["gripper"] += [gripper] * n
        rows["preshape"] += [preshape] * n
        rows["context"] += [context] * n
        rows["hypothesis_id"] += list(ids)
        rows["outcome"] += list(outcomes)

    next_id = {}
    for (obj, gripper, preshape, target), (tp, fn, fp, tn) in counts.items():
        n = tp + fn + fp + tn
        start = next_id.get((obj, gripper, preshape), 0)
        next_id[(obj, gripper, preshape)] = start + n
        ids = np.arange(start, start + n)
        s = np.repeat([True, False, True, False], [tp, fn, fp, tn])
        t = np.repeat([True, True, False, False], [tp, fn, fp, tn])
        src = np.where(s, "success", rng.choice(failures, n))
        tgt = np.where(t, "success", rng.choice(failures, n))
        add(obj, gripper, preshape, source, ids, src)
        add(obj, gripper, preshape, target, ids, tgt)
        for other in targets:
            if other != target:
                add(obj, gripper, preshape, other, ids, ["collision"] * n)
    df = pd.DataFrame(rows)
    df["hypothesis_id"] = df["hypothesis_id"].astype(np.int64)
    return df


@pytest.fixture(scope="module")
def paper_trials():
    """Trials reproducing all of Table 3 (about 200k hypotheses, 3 contexts)."""
    counts = {(o, g, p, TARGETS[t]): c for o, t, g, p, c in cells()}
    return build_trials(counts)

"""Every ``--csv`` output of the CLI is one long-format table that ``pandas.read_csv`` loads as
it is, with the documented columns (issue 15, "Tidy tables")."""

from __future__ import annotations

import io
from pathlib import Path

import pandas as pd
import pytest

from grasplens.analysis.tables import TRANSFER_LONG_COLUMNS
from grasplens.cli import main
from grasplens.database import read
from tests.cli_run import run


@pytest.fixture(scope="module")
def two_contexts(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("csv") / "mug-db"
    argv = ["simulate", "mug", "--context", "free_float", "--context", "table:0",
            "--hypotheses", "120", "--workers", "1", "--no-progress",
            "--out", str(out)]  # fmt: skip
    assert main(argv) == 0
    return out


def test_transfer_csv_is_one_long_table_with_the_counts_and_rates(capsys, two_contexts):
    code, out, err = run(capsys, ["transfer", str(two_contexts), "--csv"])
    assert code == 0, err
    table = pd.read_csv(io.StringIO(out))
    assert list(table.columns) == list(TRANSFER_LONG_COLUMNS)
    assert len(table) == 1  # one source, target, gripper, preshape and object
    row = table.iloc[0]
    assert (row.source, row.target, row.object) == ("free_float", "table:0", "mug")
    trials = read(two_contexts)
    both = trials.pivot_table(
        index="hypothesis_id", columns="context", values="outcome", aggfunc="first"
    )
    collides = both.isin(["collision", "object_collision"]).any(axis=1)
    kept = both[~collides] == "success"
    assert row.tp == int((kept["free_float"] & kept["table:0"]).sum())
    assert row.fp == int((kept["free_float"] & ~kept["table:0"]).sum())
    assert row.tp + row.fn + row.fp + row.tn + row.n_dropped == len(both)
    free = trials[trials["context"] == "free_float"]
    assert row.source_success_rate_all == pytest.approx((free["outcome"] == "success").mean())
    # Undefined MCC / precision are empty fields, read back as NaN (never 0 or "-").
    assert table["mcc"].dtype.kind == "f" and table["precision"].dtype.kind == "f"
    assert "-" not in out.splitlines()[1].split(",")


def test_transfer_metrics_csv_has_a_row_per_metric_and_context_and_a_reason(capsys, two_contexts):
    code, out, err = run(capsys, ["transfer", str(two_contexts), "--metrics", "--csv"])
    assert code == 0, err
    table = pd.read_csv(io.StringIO(out))
    assert list(table.columns) == ["object", "gripper", "preshape", "context", "metric", "n",
                                   "n_success", "n_failure", "n_nan", "auc", "reason"]  # fmt: skip
    assert not table.duplicated(["object", "gripper", "preshape", "context", "metric"]).any()
    assert set(table["context"]) == {"free_float", "table:0"}
    # An undefined AUC says why; a defined one has an empty reason.
    assert table.loc[table["auc"].isna(), "reason"].notna().all()
    assert table.loc[table["auc"].notna(), "reason"].isna().all()


def test_metrics_text_leaves_out_an_all_blank_reason_column(capsys, two_contexts):
    code, out, _ = run(capsys, ["transfer", str(two_contexts), "--metrics", "--json"])
    import json

    rows = json.loads(out)
    code, text, err = run(capsys, ["transfer", str(two_contexts), "--metrics"])
    assert code == 0, err
    assert ("reason" in text.splitlines()[0]) == any(r["reason"] for r in rows)


def test_db_summary_csv_is_one_row_per_group_and_context(capsys, two_contexts):
    code, out, err = run(capsys, ["db", "summary", str(two_contexts), "--csv"])
    assert code == 0, err
    table = pd.read_csv(io.StringIO(out))
    assert list(table.columns[:10]) == ["object", "gripper", "preshape", "context", "n",
                                        "n_collision", "n_simulated", "n_success",
                                        "success_rate", "success_rate_all"]  # fmt: skip
    assert all(c.startswith("n_outcome_") for c in table.columns[10:])
    assert table["context"].tolist() == ["free_float", "table:0"]
    assert (table["n"] == 120).all()
    outcomes = [c for c in table.columns if c.startswith("n_outcome_")]
    assert (table[outcomes].sum(axis=1) == 120).all()

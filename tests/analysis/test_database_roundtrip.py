"""The analyses on a frame as grasplens.database.read returns it (Arrow-backed strings, list
columns as object arrays), against the database's own summary."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose

from grasplens import database
from grasplens.analysis import confusion, metric_auc, success_table
from grasplens.quality import analytic_quality, quality_table

OUTCOMES_FF = ["success", "success", "failure_missed", "success", "object_collision", "success"]
OUTCOMES_T0 = ["success", "collision", "success", "failure_dropped", "success", "sim_failure"]


def _row(i, context, outcome):
    rng = np.random.default_rng(i)
    d = rng.normal(size=(3, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    simulated = outcome not in ("collision", "object_collision")
    n = 3 if simulated else 0
    return {
        "hypothesis_id": i,
        "object": "ball",
        "gripper": "pg70",
        "preshape": "default",
        "context": context,
        "outcome": outcome,
        "contact_pos": 0.03 * d[:n],
        "contact_normal": -d[:n],
        "contact_force": np.ones(n),
        "contact_finger": np.arange(n, dtype=np.int16),
        "n_contacts": n,
    }


@pytest.fixture(scope="module")
def trials(tmp_path_factory):
    out = tmp_path_factory.mktemp("db")
    database.open_run(out, {"seed": 1})
    rows = [_row(i, "free_float", o) for i, o in enumerate(OUTCOMES_FF)]
    rows += [_row(i, "table:0", o) for i, o in enumerate(OUTCOMES_T0)]
    database.write_batch(out, rows)
    return out, database.read(out)


def test_confusion_from_a_database(trials):
    _, df = trials
    row = confusion(df, "free_float", "table:0").iloc[0]
    # ids: 0 TP; 1 dropped (table collision); 2 FN; 3 FP; 4 dropped (object collision);
    # 5 FP (sim_failure in the target counts as a failure).
    assert (row.tp, row.fn, row.fp, row.tn) == (1, 1, 2, 0)
    assert (row.n_dropped, row.n_sim_failure) == (2, 1)
    # (1·0 − 2·1) / sqrt(3·2·2·1) = −2/√12; TP/(TP+FP) = 1/3.
    assert_allclose(row.mcc, -2 / np.sqrt(12))
    assert_allclose(row.precision, 1 / 3)


def test_success_table_matches_database_summary(trials):
    out, df = trials
    table = success_table(df, "free_float")
    summary = database.summary(out).set_index(["object", "context"])
    for context in ("free_float", "table:0"):
        cell = table.loc[("ball", context), ("pg70", "default")]
        assert_allclose(
            cell["without collisions"], 100 * summary.loc[("ball", context), "success_rate"]
        )
        assert_allclose(
            cell["with collisions"], 100 * summary.loc[("ball", context), "success_rate_all"]
        )


def test_quality_and_auc_from_a_database(trials):
    _, df = trials
    metrics = quality_table(df, np.zeros(3), mu=0.5)
    assert len(metrics) == len(df)
    first = df.iloc[0]
    q = analytic_quality(np.stack(first.contact_pos), np.stack(first.contact_normal), np.zeros(3))
    assert_allclose(metrics["epsilon"].iloc[0], q.epsilon)
    collided = metrics["outcome"].isin(["collision", "object_collision"])
    assert (metrics.loc[collided, "reason"] == "no contacts").all()
    auc = metric_auc(metrics, ["epsilon"], by="context")
    assert set(auc["context"]) == {"free_float", "table:0"}

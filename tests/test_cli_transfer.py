"""``grasplens transfer``: the tables name the paper by its short name, an undefined value is
``n/a`` (JSON null), never "-", and ``--json`` is there wherever a table is printed."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from grasplens._numbers import UNDEFINED
from grasplens.analysis.transfer import PAPER_SHORT, PAPER_TITLE
from grasplens.report.papers import PAPERS
from tests.bad_inputs.catalogue import small_database
from tests.cli_run import run
from tests.report.conftest import make_database


@pytest.fixture(scope="module")
def database(tmp_path_factory) -> Path:
    # table:1 holds no success: its MCC against free_float is undefined.
    return make_database(tmp_path_factory.mktemp("cli-transfer") / "box-db", preshapes=("c0",))


def test_the_analysis_names_the_paper_as_the_report_does():
    assert (PAPER_SHORT, PAPER_TITLE) == (PAPERS["seed001"].short, PAPERS["seed001"].title)


def test_tables_are_titled_by_the_papers_short_name_and_undefined_is_n_a(capsys, database):
    code, out, err = run(capsys, ["transfer", str(database)])
    assert code == 0, err
    for table in ("Table 2", "Table 3", "Table 4"):
        assert f"({PAPER_SHORT}, {table})" in out
    assert "seed" not in out.lower()
    mcc = out[out.index("Table 4") :].split("\n\n")[0]
    (row,) = [line for line in mcc.splitlines() if "table:1" in line]
    assert row.split()[-1] == UNDEFINED
    assert not re.search(r"\s-\s*$", out, re.MULTILINE)  # no "-" standing for a value


def test_json_has_null_where_the_text_has_n_a(capsys, database):
    code, out, _ = run(capsys, ["transfer", str(database), "--json"])
    assert code == 0
    cells = json.loads(out)["mcc"]["cells"]
    (undefined,) = [c for c in cells if c["target"] == "table:1"]
    assert undefined["value"] is None


@pytest.fixture(scope="module")
def simulated(tmp_path_factory) -> Path:
    """A real run (the metrics are recomputed from its objects and gripper): a 5 cm box, 8
    hypotheses in free_float and table:0, where some metrics have too few grasps for an AUC."""
    return small_database(tmp_path_factory.mktemp("cli-transfer") / "simulated")


def test_metrics_text_prints_undefined_auc_as_n_a_and_json_as_null(capsys, simulated):
    code, out, err = run(capsys, ["transfer", str(simulated), "--metrics"])
    assert code == 0, err
    rows = [line.split() for line in out.splitlines()[1:]]
    assert rows and all("-" not in r for r in rows)
    code, js, _ = run(capsys, ["transfer", str(simulated), "--metrics", "--json"])
    records = json.loads(js)
    undefined = [r for r in records if r["auc"] is None]
    assert undefined and sum(r.count(UNDEFINED) for r in rows) >= len(undefined)

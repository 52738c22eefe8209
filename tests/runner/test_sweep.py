"""Running a parameter sweep: resumable, the same rows whatever the workers, and the physical
trends of seed 003 on a small sweep (one shared sweep, built once for the module)."""

from __future__ import annotations

import dataclasses
import json
import shutil

import numpy as np
import pandas as pd
import pytest

from grasplens.database.ledger import LEDGER_FILE
from grasplens.database.sweep import SAMPLES_DIR, SWEEP_SCHEMA, read_sweep
from grasplens.errors import ConfigError, DatabaseError
from grasplens.runner.sweep import BATCH, SweepConfig, run_sweep
from grasplens.sim.sweep import OBJECT_TYPES


@pytest.fixture(scope="module")
def swept(tmp_path_factory):
    """800 samples of seed 3 (200 per object type), two workers, and the progress calls."""
    out = tmp_path_factory.mktemp("sweep") / "db"
    calls: list[tuple[int, int]] = []
    stats = run_sweep(
        SweepConfig(samples=800, seed=3), out, workers=2, progress=lambda d, t: calls.append((d, t))
    )
    return out, stats, calls, read_sweep(out)


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    """150 samples (three batches) of seed 5 with one worker."""
    out = tmp_path_factory.mktemp("small") / "db"
    config = SweepConfig(samples=150, seed=5)
    run_sweep(config, out, workers=1)
    return config, out, read_sweep(out)


def test_a_sweep_stores_every_planned_sample_with_the_contracts_columns(swept):
    out, stats, calls, table = swept
    assert (stats.planned, stats.done, stats.skipped) == (800, 800, 0)
    assert list(table.columns) == SWEEP_SCHEMA.names
    np.testing.assert_array_equal(table["sample_id"], np.arange(800))
    assert calls[0] == (0, 800) and calls[-1] == (800, 800)
    assert sum(stats.outcomes.values()) == 800
    assert (table["success"] == (table["outcome"] == "success")).all()
    assert table.loc[table["success"], "reason"].isna().all()
    assert set(table["type_name"]) == set(OBJECT_TYPES)
    config = json.loads((out / "run.json").read_text())["config"]
    assert config["kind"] == "parameter_sweep" and config["space"]["shake"]["cycles"] == 2


def _rate(table: pd.DataFrame, types: tuple[str, ...], levels: range) -> float:
    rows = table[table["type_name"].isin(types) & table["force"].isin(levels)]
    assert len(rows) > 40  # enough samples for the margins below
    return float(rows["success"].mean())


def test_more_force_does_not_lower_success(swept):
    table = swept[3]
    for types in (("handle_smooth", "no_handle_smooth"), ("handle_rough", "no_handle_rough")):
        low, high = _rate(table, types, range(1, 4)), _rate(table, types, range(8, 11))
        assert high >= low, (types, low, high)
    # On the smooth surfaces the weak levels slip: the gap is large (measured ~0.1 vs ~0.7).
    smooth = ("handle_smooth", "no_handle_smooth")
    assert _rate(table, smooth, range(8, 11)) - _rate(table, smooth, range(1, 4)) > 0.3


def test_level_one_never_holds_and_rough_holds_at_lower_force_than_smooth(swept):
    table = swept[3]
    assert not table.loc[table["force"] == 1, "success"].any()
    rough = _rate(table, ("handle_rough", "no_handle_rough"), range(2, 4))
    smooth = _rate(table, ("handle_smooth", "no_handle_smooth"), range(2, 4))
    assert rough > smooth + 0.3


def test_the_rows_do_not_depend_on_the_number_of_workers(small, tmp_path):
    config, _out, one = small
    run_sweep(config, tmp_path / "two", workers=2)
    pd.testing.assert_frame_equal(read_sweep(tmp_path / "two"), one)


def test_a_stopped_sweep_resumes_without_losing_or_duplicating(small, tmp_path):
    config, out, whole = small
    # What a run killed after its first batch leaves: run.json, one part file and its line in
    # the ledger of committed parts.
    partial = tmp_path / "partial"
    (partial / SAMPLES_DIR).mkdir(parents=True)
    shutil.copy(out / "run.json", partial / "run.json")
    first = sorted((out / SAMPLES_DIR).glob("part-0-*.parquet"))[0]
    shutil.copy(first, partial / SAMPLES_DIR / first.name)
    lines = (out / LEDGER_FILE).read_text().splitlines(keepends=True)
    (partial / LEDGER_FILE).write_text("".join(x for x in lines if f"/{first.name}" in x))
    (partial / SAMPLES_DIR / ".tmp-0123abcd-part-64-x.parquet").write_bytes(b"half")
    with pytest.warns(Warning, match="holds 64 of 150 planned samples"):
        read_sweep(partial)
    stats = run_sweep(config, partial, workers=1)
    assert (stats.planned, stats.done, stats.skipped) == (150 - BATCH, 150 - BATCH, BATCH)
    pd.testing.assert_frame_equal(read_sweep(partial), whole)
    assert not list((partial / SAMPLES_DIR).glob(".tmp-*"))  # the leftover is cleaned up
    again = run_sweep(config, partial, workers=1)
    assert again.done == 0 and again.skipped == 150


def test_resuming_with_another_configuration_names_the_difference(small):
    config, out, _ = small
    with pytest.raises(DatabaseError, match=r"'seed': 5 \(stored\) != 6 \(new\)"):
        run_sweep(dataclasses.replace(config, seed=6), out, workers=1)


def test_invalid_sweep_configuration_is_refused():
    with pytest.raises(ConfigError, match="samples=0"):
        SweepConfig(samples=0)
    with pytest.raises(ConfigError, match="seed=-1"):
        SweepConfig(seed=-1)
    with pytest.raises(ConfigError, match="workers=0"):
        run_sweep(SweepConfig(samples=1), "/nonexistent-never-made", workers=0)


def test_workers_above_the_cores_are_capped_with_one_warning(tmp_path):
    import warnings

    from grasplens.errors import GraspLensWarning
    from grasplens.runner.local import default_workers

    config = SweepConfig(samples=4, seed=1)
    cores = default_workers()
    with pytest.warns(GraspLensWarning, match=f"{cores + 5} workers asked for.*using {cores}"):
        run_sweep(config, tmp_path / "s", workers=cores + 5)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        run_sweep(config, tmp_path / "s", workers=cores)
    with pytest.raises(ConfigError, match="workers=0; expected at least 1"):
        run_sweep(config, tmp_path / "s", workers=0)

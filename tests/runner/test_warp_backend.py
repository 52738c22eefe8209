"""The warp backend through a whole run: the same writer, lock and resume as the CPU backends,
the CPU's collision outcomes bit for bit, the engine recorded, and clear errors."""

from __future__ import annotations

import json

import pandas as pd
import pytest
from click.testing import CliRunner

from grasplens.cli import cli
from grasplens.database import read, verify
from grasplens.errors import ConfigError, DatabaseError, IncompleteDatabaseWarning
from grasplens.runner import RunConfig, simulate

pytest.importorskip("mujoco_warp", reason="the warp backend needs 'pip install grasplens[gpu]'")

from grasplens.runner.warp_backend import WarpBackend  # noqa: E402

CONFIG = RunConfig(objects=("mug",), contexts=("free_float", "table:0"), hypotheses=200, seed=3)
COLLISIONS = ("collision", "object_collision")


def _backend() -> WarpBackend:
    return WarpBackend(nworld=8, device="cpu")


def _rows(out):
    return read(out).drop(columns=["wall_time"]).reset_index(drop=True)


@pytest.fixture(scope="module")
def warp_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("warp") / "db"
    stats = simulate(CONFIG, out, workers=2, execute_tasks=_backend())
    return out, stats


def test_a_warp_run_is_a_complete_database_that_records_its_engine(warp_run):
    out, stats = warp_run
    assert stats.done == 400 and stats.skipped == 0
    assert verify(out).ok
    doc = json.loads((out / "run.json").read_text())
    assert doc["config"]["physics"] == "mujoco_warp"
    assert doc["backends"] == ["warp (mujoco_warp 4.0.0, warp 1.20.1, cpu)"]
    rows = read(out)
    assert rows.groupby("context").hypothesis_id.nunique().to_dict() == {
        "free_float": 200, "table:0": 200
    }  # fmt: skip
    assert {"success", "failure_missed"} <= set(rows.outcome)


def test_collisions_are_those_of_the_cpu_backend_bit_for_bit(warp_run, tmp_path):
    out, _ = warp_run
    simulate(CONFIG, tmp_path / "cpu", workers=1)
    cpu, warp = _rows(tmp_path / "cpu"), _rows(out)
    assert (cpu.outcome.isin(COLLISIONS) == warp.outcome.isin(COLLISIONS)).all()
    hit = cpu.outcome.isin(COLLISIONS)
    pd.testing.assert_frame_equal(cpu[hit], warp[hit])
    simulated = ~hit
    assert (cpu.outcome[simulated] == warp.outcome[simulated]).mean() >= 0.85


def test_an_interrupted_warp_run_resumes_without_loss_or_duplicates(warp_run, tmp_path):
    def interrupt(done, total):
        if done > 0:
            raise KeyboardInterrupt

    out = tmp_path / "db"
    with pytest.raises(KeyboardInterrupt):
        simulate(CONFIG, out, workers=2, execute_tasks=_backend(), progress=interrupt)
    with pytest.warns(IncompleteDatabaseWarning, match=r"of 400 planned trials stored"):
        assert 0 < len(read(out)) < 400
    stats = simulate(CONFIG, out, workers=2, execute_tasks=_backend())
    assert stats.skipped > 0 and stats.skipped + stats.done == 400
    pd.testing.assert_frame_equal(_rows(warp_run[0]), _rows(out))


def test_a_database_is_resumed_only_by_the_engine_that_began_it(warp_run, tmp_path):
    out, _ = warp_run
    with pytest.raises(
        ConfigError,
        match=rf"^'{out}' was simulated with MuJoCo Warp \(--backend warp\); resume it with the "
        r"same engine, not CPU MuJoCo \(--backend local or ray\), or choose a new --out folder$",
    ):
        simulate(CONFIG, out, workers=1)
    small = RunConfig(objects=("box",), hypotheses=2)
    simulate(small, tmp_path / "cpu", workers=1)
    with pytest.raises(ConfigError, match=r"was simulated with CPU MuJoCo .* not MuJoCo Warp"):
        simulate(small, tmp_path / "cpu", execute_tasks=_backend())
    # Had the engine check been skipped, the configuration comparison would still refuse it.
    from grasplens.database import lock_run, open_run
    from grasplens.runner.local import _config_of

    plan = CONFIG.resolve()
    with lock_run(out), pytest.raises(DatabaseError, match=r"differing keys: 'physics'"):
        open_run(out, _config_of(plan, simulate), plan=plan.identity())


def test_bad_worlds_devices_and_addresses_are_refused(tmp_path):
    with pytest.raises(ConfigError, match=r"--nworld 0; expected a whole number of worlds >= 1"):
        WarpBackend(nworld=0)
    with pytest.raises(ConfigError, match=r"--device 'cuda:7': .*; this machine has cpu"):
        WarpBackend(device="cuda:7")
    with pytest.raises(ConfigError, match="--address 'auto' needs --backend ray; the warp backend"):
        simulate(CONFIG, tmp_path / "x", backend="warp", address="auto")


def test_the_cli_runs_warp_and_refuses_its_options_elsewhere(tmp_path):
    runner = CliRunner()
    out = tmp_path / "box-db"
    args = ["simulate", "box", "--hypotheses", "10", "--no-progress", "--out", str(out)]
    result = runner.invoke(cli, [*args, "--backend", "warp", "--nworld", "4", "--device", "cpu"])
    assert result.exit_code == 0, result.output
    assert "10 trials simulated, 0 already stored" in result.output
    assert json.loads((out / "run.json").read_text())["config"]["physics"] == "mujoco_warp"
    result = runner.invoke(cli, [*args, "--nworld", "4"])
    assert result.exit_code == 2
    assert "--nworld applies to --backend warp (not local)" in result.output
    result = runner.invoke(cli, [*args, "--backend", "warp", "--address", "auto"])
    assert result.exit_code == 2
    assert "--address applies to --backend ray; the warp backend has none" in result.output

"""``grasplens simulate`` stopped by SIGTERM (a cluster's scheduler, ``kill``) as by Ctrl-C: what
the workers finished is stored, the user is told how to go on (exit 130), and the same command
finishes the run with every planned trial once."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import pytest

from grasplens.database import read
from grasplens.errors import IncompleteDatabaseWarning

HYPOTHESES = 2000  # about 2 s with two workers here
KEY = ["object", "gripper", "preshape", "context", "hypothesis_id"]


def _command(out) -> list[str]:
    # A small sphere: most hypotheses are simulated (a big box's mostly start in collision).
    return [sys.executable, "-m", "grasplens", "simulate", "sphere:0.02", "--context", "free_float",
            "--hypotheses", str(HYPOTHESES), "--workers", "2", "--no-progress",
            "--out", str(out)]  # fmt: skip


@pytest.mark.parametrize("group", [False, True], ids=["main-process", "process-group"])
def test_sigterm_says_how_to_resume_and_the_same_command_finishes_the_run(tmp_path, group):
    """``group``: SIGTERM to every process of the run, as a scheduler or ``kill -- -PGID`` sends
    it: the forked workers end at once, without a traceback of their own."""
    out = tmp_path / "db"
    env = {**os.environ, "MUJOCO_GL": "egl"}
    proc = subprocess.Popen(_command(out), stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, env=env, start_new_session=group)  # fmt: skip
    try:
        deadline = time.monotonic() + 60
        while not (out / "run.json").is_file():  # the run has begun writing OUT
            assert proc.poll() is None, proc.communicate()[1]
            assert time.monotonic() < deadline, "the run wrote no run.json within 60 s"
            time.sleep(0.01)
        time.sleep(0.2)  # the workers have their first batches
        assert proc.poll() is None, "the run ended before it could be stopped"
        if group:
            os.killpg(proc.pid, signal.SIGTERM)
        else:
            proc.send_signal(signal.SIGTERM)  # the main process only, as `kill PID` does
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 130, err
    assert err.strip().splitlines()[-1] == "interrupted; rerun the same command to resume"
    assert "Traceback" not in err
    with pytest.warns(IncompleteDatabaseWarning, match="planned trials stored"):
        partial = read(out)
    if group:  # the workers ended mid-batch: what they had committed stays, nothing else
        assert len(partial) < HYPOTHESES
    else:
        assert 0 < len(partial) < HYPOTHESES  # the batches in flight were finished and stored
    assert not partial.duplicated(KEY).any()

    done = subprocess.run(_command(out), capture_output=True, text=True, env=env, timeout=300)
    assert done.returncode == 0, done.stderr
    stored = len(partial)
    assert f"{HYPOTHESES - stored} trials simulated, {stored} already stored" in done.stderr
    rows = read(out)
    assert not rows.duplicated(KEY).any()
    assert sorted(rows["hypothesis_id"]) == list(range(HYPOTHESES))

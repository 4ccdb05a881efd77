"""Runs that are killed, interrupted or started together: no lost result, nothing that looks complete but is not."""

import json
import os
import signal
import subprocess
import time
from pathlib import Path

import pandas as pd
import pytest

from tests.helpers.cli import start
from tests.helpers.runs import status, wait_for

pytestmark = pytest.mark.e2e  # child processes, killed and signalled

LONG = ["learner=pd_q_first", "trials=2000", "output.progress=never"]  # about 10 s, killed after 1-2 s


def figures(path: Path, tmp_path: Path):
    return subprocess.run(["flexilc", "figures", str(path), "--out", str(tmp_path / "fig")], capture_output=True,
                          text=True, timeout=300)


def test_sigkill_during_the_trials_leaves_nothing_that_reads_as_complete(tmp_path):
    run = tmp_path / "killed"
    proc = start(*LONG, "output.rerun=false", f"hydra.run.dir={run}")
    wait_for(lambda: status(run) == "running")
    time.sleep(1.0)
    proc.kill()
    proc.wait()
    assert status(run) == "running" and not (run / "errors.parquet").exists()
    res = figures(run, tmp_path)
    assert res.returncode == 2 and "status running" in res.stderr and len(res.stderr.strip().splitlines()) == 1
    again = subprocess.run(["flexilc", "run", "trials=2", f"hydra.run.dir={tmp_path / 'again'}"], capture_output=True,
                           text=True, timeout=300)
    assert again.returncode == 0 and status(tmp_path / "again") == "complete"


def test_sigkill_during_the_final_writes_leaves_nothing_that_reads_as_complete(tmp_path):
    run = tmp_path / "killed"
    proc = start("learner=pd_q_first", "trials=150", "output.progress=never", f"hydra.run.dir={run}")
    wait_for(lambda: any(p.name.endswith(".partial") for p in run.glob(".*")) if run.exists() else False)
    proc.kill()
    proc.wait()
    assert status(run) == "running"
    assert figures(run, tmp_path).returncode == 2


def test_sigterm_ends_the_run_cleanly_with_the_finished_trials(tmp_path):
    run = tmp_path / "term"
    proc = start(*LONG, "output.rerun=false", f"hydra.run.dir={run}")
    wait_for(lambda: (run / ".errors.parquet.partial").exists())  # the first trial is being written
    time.sleep(0.5)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=300)
    assert proc.returncode == 130 and err.strip().splitlines()[-1].startswith("flexilc: interrupted: SIGTERM")
    info = json.loads((run / "run.json").read_text())
    assert info["status"] == "interrupted" and info["signal"] == "SIGTERM" and info["trials_completed"] > 0
    summary = pd.read_parquet(run / "summary.parquet")
    assert summary.trial.max() == info["trials_completed"]
    assert pd.read_parquet(run / "errors.parquet").trial.max() == info["trials_completed"]


def test_a_killed_multirun_job_is_named_and_the_finished_ones_render(tmp_path):
    sweep = tmp_path / "sweep"
    proc = start("-m", "learner=pd_q_first", "trials=3,2000,3", "output.rerun=false", "output.progress=never",
                 f"hydra.sweep.dir={sweep}")
    job = "1_learner=pd_q_first,trials=2000"  # the overrides name the folder (output.* keys left out)
    wait_for(lambda: status(sweep / job) == "running")
    time.sleep(0.5)
    proc.kill()
    proc.wait()
    res = figures(sweep, tmp_path)
    assert res.returncode == 0, res.stderr
    skipped = [line for line in res.stderr.splitlines() if line.startswith("flexilc: skipped")]
    assert len(skipped) == 1 and job in skipped[0] and "status running" in skipped[0]
    assert list((tmp_path / "fig").glob("*.png"))


def test_four_runs_started_together_give_four_complete_results(tmp_path):
    procs = [start("trials=2", "output.rerun=false", cwd=tmp_path) for _ in range(4)]
    for proc in procs:
        _, err = proc.communicate(timeout=300)
        assert proc.returncode == 0, err
    runs = sorted((tmp_path / "outputs" / "runs").iterdir())
    assert len(runs) == 4 and all(status(r) == "complete" for r in runs)
    assert all(len(pd.read_parquet(r / "summary.parquet")) == 4 for r in runs)


def test_a_run_directory_that_holds_a_run_is_not_reused(tmp_path):
    run = tmp_path / "run"
    first = subprocess.run(["flexilc", "run", "trials=2", f"hydra.run.dir={run}"], capture_output=True, text=True)
    assert first.returncode == 0
    snapshot = (run / ".hydra" / "config.yaml").read_text()
    second = subprocess.run(["flexilc", "run", "trials=5", f"hydra.run.dir={run}"], capture_output=True, text=True)
    assert second.returncode == 2 and "holds another run" in second.stderr
    assert (run / ".hydra" / "config.yaml").read_text() == snapshot and os.path.exists(run / "run.rrd")

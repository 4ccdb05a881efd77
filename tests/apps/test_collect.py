"""`flexilc collect` on sweeps that were killed, and with the histories merged."""

import subprocess
import sys

import pandas as pd
import pytest

from tests.helpers.cli import cli_result, start
from tests.helpers.runs import status, wait_for

pytestmark = pytest.mark.e2e  # real sweeps (one in a child process, killed) and flexilc collect through its entry point


def collect(*args):
    return cli_result(None, "collect", *args)


def test_a_killed_sweep_is_collected_and_its_incomplete_jobs_are_listed(tmp_path):
    sweep = tmp_path / "sweep"
    proc = start("-m", "learner=pd_q_first", "trials=3,2000,3", "output.rerun=false", "output.progress=never",
                 f"hydra.sweep.dir={sweep}")
    wait_for(lambda: status(sweep / "1_learner=pd_q_first,trials=2000") == "running")
    proc.kill()
    proc.wait()
    res = collect(sweep)
    assert res.returncode == 0, res.stderr
    assert "3 jobs (1 complete, 1 not started, 1 running)" in res.stdout
    lines = res.stderr.splitlines()
    assert len(lines) == 2
    assert lines[0].startswith("flexilc: job 1 running: still running, or killed")
    assert lines[1].startswith("flexilc: job 2 not started: the sweep ended before this job started (learner=pd_q_first trials=3")
    jobs = pd.read_parquet(sweep / "collected" / "jobs.parquet")
    assert list(jobs.status) == ["complete", "running", "not started"] and list(jobs.trials) == [3, 2000, 3]
    table = [line.split() for line in res.stdout.splitlines()[1:-1]]  # per swept value, after its heading
    assert table == [["swept", "value", "jobs", "median", "range"],
                     ["trials=3", "1", f"{jobs.final_max_abs_e_q[0]:.4g}", "1", "not", "complete"],
                     ["trials=2000", "0", "-", "1", "not", "complete"]]
    summary = pd.read_parquet(sweep / "collected" / "summary.parquet")
    assert set(summary.job) == {0} and len(summary) == 3 * 2
    # the sweeper's closing report of the same sweep: its two incomplete jobs and the counts, read without pandas
    code = ("import sys; from pathlib import Path; from flexilc.apps.collect import sweep_report; "
            f"print(*sweep_report(Path({str(sweep)!r})), 'pandas' in sys.modules, sep='\\n')")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.splitlines()
    assert out[:2] == lines and out[3] == "False", out
    assert out[2] == (f"flexilc: sweep {sweep}: 3 jobs: 1 complete, 1 not started, 1 running; "
                      f"`flexilc collect {sweep}` merges them")


def test_histories_are_merged_on_request_with_the_swept_columns(tmp_path):
    sweep = tmp_path / "sweep"
    res = cli_result(None, "run", "-m", "learner=pd_q_first", "sim.dt=0.002,0.001", "trials=2",
                     "output.histories=last", "output.rerun=false", f"hydra.sweep.dir={sweep}")
    assert res.returncode == 0, res.stderr
    res = collect(sweep, "--histories", "--no-figures")
    assert res.returncode == 0, res.stderr
    jobs = pd.read_parquet(sweep / "collected" / "jobs.parquet")
    lines = res.stdout.splitlines()
    assert lines[0].startswith("final max|e_q| (rad, worst joint, last trial) of the complete jobs: median and range")
    assert [line.split() for line in lines[2:4]] == [[f"sim.dt={dt}", "1", f"{e:.4g}"] for dt, e in
                                                     sorted(zip(jobs["sim.dt"], jobs.final_max_abs_e_q, strict=True))]
    assert (sweep / "collected" / "sweep.rrd").exists() and "sweep.rrd (`flexilc view" in lines[-1]
    errors = pd.read_parquet(sweep / "collected" / "errors.parquet")
    assert errors["sim.dt"].dtype == float and set(errors.trial) == {2}  # `last` keeps the last trial
    for dt, job in errors.groupby("sim.dt"):
        run = next(p for p in sweep.iterdir() if p.name.endswith(f"sim.dt={dt},trials=2"))
        own = pd.read_parquet(run / "errors.parquet")
        assert len(job) == len(own) == round(3.0 / dt + 1) * 2
        assert (job.e_q.to_numpy() == own.e_q.to_numpy()).all()
    assert not (sweep / "collected" / "figures").exists()
    damaged = next(p for p in sweep.iterdir() if p.name.startswith("1_"))
    (damaged / "summary.parquet").write_bytes(b"PAR1 not parquet")
    res = collect(sweep, "--no-figures")
    assert res.returncode == 0 and "(1 complete, 1 unreadable)" in res.stdout
    assert "flexilc: job 1 unreadable: summary.parquet is not readable Parquet" in res.stderr


def test_not_a_sweep_is_one_line(tmp_path):
    res = collect(tmp_path)
    assert res.returncode == 2 and res.stderr.strip().count("\n") == 0
    assert "not a sweep directory" in res.stderr

"""The job behind `flexilc run`: a sweep's jobs share one build of what does not change between them."""

import pyarrow.parquet as pq
import pytest

import flexilc.config.build as build
from tests.helpers.cli import cli_result

pytestmark = pytest.mark.e2e  # real sweeps through flexilc run


def test_a_sweep_over_seeds_builds_its_loops_once_and_writes_what_separate_runs_write(capsys, tmp_path, monkeypatch):
    """Four jobs that differ in seed and learner gains (the basic launcher: its jobs run in this process) build
    the plant, loops and checks once; a second sweep builds them afresh (its own cache); each job's
    summary.parquet equals that of the same overrides run alone."""
    built = []
    real = build._checked_loops
    monkeypatch.setattr(build, "_checked_loops", lambda cfg, grid: built.append(1) or real(cfg, grid))
    common = ["learner=pd_q_first", "scenario=disturbance", "trials=3", "sim.T=1.0", "output.rerun=false",
              "output.histories=summary"]
    for sweep in ("a", "b"):
        done = cli_result(capsys, "run", "-m", *common, "seed=0,1", "learner.B=[[40]],[[30]]",
                          f"hydra.sweep.dir={tmp_path / sweep}", "hydra.sweep.subdir=${hydra.job.num}")
        assert done.returncode == 0, done.stderr
    assert len(built) == 2, f"{len(built)} builds of the loops for two sweeps of four jobs"
    jobs = sorted((tmp_path / "a").glob("*/summary.parquet"))
    assert len(jobs) == 4
    for job in jobs:
        overrides = (job.parent / ".hydra" / "overrides.yaml").read_text().split("\n")
        values = [line[2:] for line in overrides if line.startswith("- ")]
        alone = tmp_path / f"alone_{job.parent.name}"
        done = cli_result(capsys, "run", *common, *values, f"hydra.run.dir={alone}")
        assert done.returncode == 0, done.stderr
        assert pq.read_table(job).equals(pq.read_table(alone / "summary.parquet")), values


def test_a_checked_sweep_resolves_its_output_sinks_once_for_every_job(capsys, tmp_path, monkeypatch):
    """hydra/launcher=flexilc checks every job before the first runs (one worker: the jobs run in this process);
    the sinks of the jobs' one output node are resolved by that check, once, and each run takes them from it."""
    import flexilc.experiment.sinks as sinks

    resolved = []
    real = sinks.check_sinks
    monkeypatch.setattr(sinks, "check_sinks", lambda output: resolved.append(1) or real(output))
    done = cli_result(capsys, "run", "-m", "hydra/launcher=flexilc", "hydra.launcher.n_jobs=1", "trials=2", "sim.T=0.5",
                      "output.rerun=false", "output.histories=summary", "seed=0,1,2", f"hydra.sweep.dir={tmp_path}",
                      "hydra.sweep.subdir=${hydra.job.num}")
    assert done.returncode == 0, done.stderr
    assert sorted(p.parent.name for p in tmp_path.glob("*/summary.parquet")) == ["0", "1", "2"]
    assert len(resolved) == 1, f"the sinks resolved {len(resolved)} times for three jobs"

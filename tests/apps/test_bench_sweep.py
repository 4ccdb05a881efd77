"""`flexilc bench --sweep` on a 4-job sweep: each figure against what it says it measures."""

import json
import os
import subprocess

import pytest

pytestmark = pytest.mark.e2e

#: One job of the bench's summary-only sweep (flexilc/apps/bench_sweep.py), run on its own.
SUMMARY_JOB = ["learner=first_order", "seed=0", "trials=30", "output.rerun=false", "output.histories=summary",
               "output.progress=never"]


def folder_bytes(path):
    return sum(p.stat().st_size for p in path.rglob("*") if p.is_file())


@pytest.mark.slow  # CI time: see pyproject's slow marker
def test_sweep_bench_figures_measure_what_they_name(tmp_path):
    res = subprocess.run(["flexilc", "bench", "--sweep", "--seeds", "1"], capture_output=True, text=True, timeout=600)
    assert res.returncode == 0, res.stderr
    out = json.loads(res.stdout)
    # --seeds 1: the four learners once each, 30 trials, and as many jobs again with full outputs
    assert (out["jobs"], out["full_jobs"], out["trials_per_job"], out["cpus"]) == (4, 4, 30, os.cpu_count())
    # hydra/launcher=flexilc writes every job's summary as the basic launcher does
    assert out["flexilc_summaries_equal"] is True and out["flexilc_s"] > 0
    # a job's time in flexilc (run.json, timed inside the job) is part of its wall time (timed by the bench)
    assert 0 < out["job_in_flexilc_median_s"] < out["basic_per_job_s"]
    assert 0 < out["job_in_flexilc_median_s_joblib"] and 0 < out["full_job_in_flexilc_median_s"] < out["full_per_job_s"]
    # Hydra's floor: an app that does nothing, swept over as many jobs, takes less than flexilc's sweep
    assert 0 < out["hydra_noop_basic_s"] < out["basic_s"] and 0 < out["hydra_noop_joblib_s"] < out["joblib_s"]
    # an empty kernel cache costs seconds of compilation that a second process with a warm one does not pay
    assert out["first_trial_compiling_s"] > out["first_trial_cache_hit_s"] + 1.0 and out["first_trial_cache_hit_s"] > 0
    # bytes per job: those of the same job's folder written here (within 50 %: other learners, the sweep's
    # multirun.yaml), and full outputs (every trial, Rerun) more than a hundred times as many
    job = tmp_path / "job"
    one = subprocess.run(["flexilc", "run", *SUMMARY_JOB, f"hydra.run.dir={job}"], capture_output=True, text=True,
                         timeout=600)
    assert one.returncode == 0, one.stderr
    written = folder_bytes(job)
    assert 0.5 * written < out["summary_bytes_per_job"] < 1.5 * written, (out["summary_bytes_per_job"], written)
    assert out["full_bytes_per_job"] > 100 * out["summary_bytes_per_job"]

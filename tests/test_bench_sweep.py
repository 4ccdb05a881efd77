"""`flexilc bench --sweep` on a 4-job sweep: one JSON object whose figures hang together."""

import json
import subprocess


def test_sweep_bench_prints_consistent_figures():
    res = subprocess.run(["flexilc", "bench", "--sweep", "--seeds", "1"], capture_output=True, text=True, timeout=600)
    assert res.returncode == 0, res.stderr
    out = json.loads(res.stdout)
    assert out["jobs"] == 4 and out["full_jobs"] == 4
    assert abs(out["speedup"] - out["basic_s"] / out["joblib_s"]) < 0.01  # the ratio of the two, up to rounding
    # a job's time in flexilc is part of its wall time; the rest is Hydra's
    assert 0 < out["job_in_flexilc_median_s"] < out["basic_per_job_s"]
    assert abs(out["job_outside_flexilc_s_basic"] + out["job_in_flexilc_median_s"] - out["basic_per_job_s"]) < 1e-3
    # the kernel cache is hit in a second process (compiling costs seconds more), and summaries are small
    assert out["first_trial_compiling_s"] > out["first_trial_cache_hit_s"] + 1.0
    assert 1_000 < out["summary_bytes_per_job"] < out["full_bytes_per_job"] / 100
    assert out["hydra_noop_basic_s"] > 0 and out["hydra_noop_joblib_s"] > 0

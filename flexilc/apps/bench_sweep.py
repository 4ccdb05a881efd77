"""``flexilc bench --sweep``: what a sweep costs per job, with the basic, flexilc's and the joblib launcher.

The same sweep (``learner=first_order,third_order,pd_q_first,pd_q_third 'seed=range(S)'``, 30
trials, ``output.rerun=false output.histories=summary``) runs with the basic launcher, then with
``hydra/launcher=flexilc`` and then with ``hydra/launcher=joblib``, one right after the other, each a
real ``flexilc run -m`` in its own process. Reported: the wall times and their ratios to the basic
launcher's, the wall time per job, whether every job's summary.parquet of the flexilc launcher equals
the basic launcher's (``flexilc_summaries_equal``), the median time a job spends in flexilc
(``wall_time_s`` of its run.json: build, trials, writes) and so the share left to Hydra (composing the
job's config, writing ``.hydra/``, the launcher). Then the numba kernels:
a fresh process's first trial with an empty kernel cache (compilation) and with a warm one (load).
Then a smaller sweep with full outputs (``output.histories=all``, Rerun on): time and bytes per job.
Last, Hydra's own floor: a Hydra app whose task returns at once, swept over as many jobs with both
launchers (Hydra's basic sweeper, which composes every job before the first starts).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

LEARNERS = "learner=first_order,third_order,pd_q_first,pd_q_third"
SUMMARY_ONLY = ["output.rerun=false", "output.histories=summary", "output.progress=never"]

_NOOP_APP = '''import hydra

@hydra.main(version_base="1.3", config_path=".", config_name="config")
def main(cfg):
    return 0

main()
'''

_FIRST_TRIAL = ("import time; t = time.perf_counter(); from flexilc.experiment.experiment import Experiment; "
                "e = Experiment.from_overrides('learner=first_order', 'trials=1'); e.run(); "
                "print(time.perf_counter() - t)")


def _sweep(out: Path, seeds: int, *extra: str) -> tuple[float, list[dict]]:
    """Run one sweep in a child process; its wall time (s) and the run.json of every job."""
    args = ["flexilc", "run", "-m", LEARNERS, f"seed=range({seeds})", "trials=30", *extra, f"hydra.sweep.dir={out}"]
    t0 = time.perf_counter()
    res = subprocess.run(args, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if res.returncode != 0:
        raise RuntimeError(f"the benchmark sweep failed ({' '.join(args)}): {res.stderr.strip()[-300:]}")
    infos = [json.loads(p.read_text()) for p in out.glob("*/run.json")]
    return wall, infos


def _noop_sweep_s(tmp: Path, jobs: int, *launcher: str) -> float:
    """Wall time of a sweep of ``jobs`` jobs of a Hydra app that does nothing."""
    app = tmp / "noop"
    app.mkdir(exist_ok=True)
    (app / "app.py").write_text(_NOOP_APP)
    (app / "config.yaml").write_text("a: 0\n")
    t0 = time.perf_counter()
    subprocess.run([sys.executable, str(app / "app.py"), "-m", f"a=range({jobs})", *launcher,
                    f"hydra.sweep.dir={app / ('sweep_' + str(len(launcher)))}"], capture_output=True, check=True)
    return time.perf_counter() - t0


def _first_trial_s(cache_dir: Path) -> float:
    env = {**os.environ, "NUMBA_CACHE_DIR": str(cache_dir)}
    res = subprocess.run([sys.executable, "-c", _FIRST_TRIAL], capture_output=True, text=True, env=env, check=True)
    return float(res.stdout.strip())


def _summaries_equal(a: Path, b: Path) -> bool:
    """Whether the sweeps in ``a`` and ``b`` have the same job folders (some), each with the same summary.parquet."""
    import pyarrow.parquet as pq

    jobs = sorted(p.parent.name for p in a.glob("*/summary.parquet"))
    return bool(jobs) and jobs == sorted(p.parent.name for p in b.glob("*/summary.parquet")) and all(
        pq.read_table(a / job / "summary.parquet").equals(pq.read_table(b / job / "summary.parquet")) for job in jobs)


def _bytes(path: Path) -> int:
    return sum(p.stat().st_size for p in path.rglob("*") if p.is_file())


def sweep_bench(seeds: int = 32, full_seeds: int = 4) -> dict:
    """The figures described in the module docstring, as one dict."""
    import importlib.util

    from flexilc.errors import ConfigError

    if importlib.util.find_spec("hydra_plugins.hydra_joblib_launcher") is None:
        raise ConfigError("bench --sweep compares with the joblib launcher: pip install -e \".[parallel]\"")
    jobs = 4 * seeds
    out = {"jobs": jobs, "trials_per_job": 30, "cpus": os.cpu_count()}
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        basic, basic_jobs = _sweep(tmp / "basic", seeds, *SUMMARY_ONLY)
        flexilc, _ = _sweep(tmp / "flexilc", seeds, *SUMMARY_ONLY, "hydra/launcher=flexilc")
        joblib, joblib_jobs = _sweep(tmp / "joblib", seeds, *SUMMARY_ONLY, "hydra/launcher=joblib")
        in_flexilc = float(np.median([j["wall_time_s"] for j in basic_jobs]))
        out.update(basic_s=round(basic, 2), flexilc_s=round(flexilc, 2), flexilc_speedup=round(basic / flexilc, 2),
                   flexilc_per_job_s=round(flexilc / jobs, 4),
                   flexilc_summaries_equal=_summaries_equal(tmp / "basic", tmp / "flexilc"),
                   joblib_s=round(joblib, 2), speedup=round(basic / joblib, 2),
                   basic_per_job_s=round(basic / jobs, 4), joblib_per_job_s=round(joblib / jobs, 4),
                   job_in_flexilc_median_s=round(in_flexilc, 4),
                   job_in_flexilc_median_s_joblib=round(float(np.median([j["wall_time_s"] for j in joblib_jobs])), 4),
                   job_outside_flexilc_s_basic=round(basic / jobs - in_flexilc, 4),
                   summary_bytes_per_job=round(_bytes(tmp / "basic") / jobs))
        cold, warm = tmp / "numba_cold", tmp / "numba_warm"
        _first_trial_s(warm)  # fills the warm cache
        out.update(first_trial_compiling_s=round(_first_trial_s(cold), 3),
                   first_trial_cache_hit_s=round(_first_trial_s(warm), 3))
        full_seeds = min(full_seeds, seeds)
        full, full_jobs = _sweep(tmp / "full", full_seeds, "output.progress=never")
        n_full = 4 * full_seeds
        out.update(full_jobs=n_full, full_per_job_s=round(full / n_full, 4),
                   full_job_in_flexilc_median_s=round(float(np.median([j["wall_time_s"] for j in full_jobs])), 4),
                   full_bytes_per_job=round(_bytes(tmp / "full") / n_full))
        out.update(hydra_noop_basic_s=round(_noop_sweep_s(tmp, jobs), 2),
                   hydra_noop_joblib_s=round(_noop_sweep_s(tmp, jobs, "hydra/launcher=joblib"), 2))
    return out

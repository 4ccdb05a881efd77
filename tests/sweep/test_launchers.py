"""Real 4-job sweeps (and one of 16) through Hydra's launchers, merged by `flexilc collect`: one job diverges, the
others complete, and every launcher gives the same numbers (jobs do not depend on process state)."""

import json
import re
import subprocess

import pandas as pd
import pytest

from tests.helpers.cli import cli_result

pytestmark = pytest.mark.e2e  # real sweeps through Hydra's launchers

# Four first-order jobs; B = 100 makes the third diverge within a few trials.
SWEEP = ["learner=first_order", "learner.B=[0.4],[0.5],[100],[0.6]", "trials=5", "output.rerun=false",
         "output.histories=summary", "output.progress=never"]


def sweep(tmp_path, *launcher):
    """The sweep through ``launcher`` in a child process; through the basic launcher (none given), which runs
    the jobs in the calling process, in this one."""
    out = tmp_path / "sweep"
    args = ["run", "-m", *SWEEP, *launcher, f"hydra.sweep.dir={out}"]
    if not launcher:
        return out, cli_result(None, *args)
    return out, subprocess.run(["flexilc", *args], capture_output=True, text=True, timeout=600)


def collect(out):
    res = cli_result(None, "collect", out)
    assert res.returncode == 0, res.stderr
    return res, pd.read_parquet(out / "collected" / "jobs.parquet"), pd.read_parquet(out / "collected" / "summary.parquet")


def check(out, res):
    """The sweep exits 3 (a job diverged) after running all four; collect reports it per job."""
    assert res.returncode == 3, res.stderr
    assert "4 jobs: 3 complete, 1 diverged" in res.stderr
    coll, jobs, summary = collect(out)
    assert "4 jobs (3 complete, 1 diverged), swept: learner.B" in coll.stdout
    assert list(jobs.job) == [0, 1, 2, 3]
    assert list(jobs.status) == ["complete", "complete", "diverged", "complete"]
    assert list(jobs["learner.B"]) == ["[0.4]", "[0.5]", "[100]", "[0.6]"]
    assert "diverged at t =" in jobs.reason[2] and (jobs.reason[jobs.status == "complete"] == "").all()
    assert (jobs.trials_completed[jobs.status == "complete"] == 5).all() and jobs.trials_completed[2] < 5
    # the summary holds every finished trial of every job, two joints each, with its job's columns
    assert len(summary) == 2 * int(jobs.trials_completed.sum())
    assert set(summary[summary.job == 2].status) == {"diverged"}
    assert (summary.groupby("job")["learner.B"].nunique() == 1).all()
    figures = {p.name for p in (out / "collected" / "figures").iterdir()}
    assert {"final_error_vs_learner.B.png", "convergence_by_learner.png"} <= figures
    return jobs.set_index("job").final_max_abs_e_q


@pytest.fixture(scope="module")
def basic_sweep(tmp_path_factory):
    out, res = sweep(tmp_path_factory.mktemp("basic"))
    return out, check(out, res)


@pytest.fixture(scope="module")
def basic_result(basic_sweep):
    return basic_sweep[1]


@pytest.fixture(scope="module")
def basic_dir(basic_sweep):
    return basic_sweep[0]


def test_basic_launcher(basic_dir):
    assert (basic_dir / "multirun.yaml").exists()
    assert (basic_dir / "0_learner.B=-0.4-,learner=first_order,trials=5" / ".hydra").is_dir()


@pytest.mark.parametrize("launcher", ["joblib", pytest.param("submitit_local", marks=pytest.mark.slow)])
def test_parallel_launchers_give_the_basic_launchers_numbers(tmp_path, launcher, basic_result):
    out, res = sweep(tmp_path, f"hydra/launcher={launcher}")
    final = check(out, res)
    pd.testing.assert_series_equal(final, basic_result, check_exact=True)


#: The lines of a job's .hydra files that name the launcher (its node, its choice, its override).
LAUNCHER_LINES = re.compile(r"^ +(_target_: hydra\S*Launcher|n_jobs: (2|-1)|- hydra/launcher=flexilc|- hydra.launcher.n_jobs=2|"
                            r"hydra/launcher: (basic|flexilc))$")


def assert_same_job_folders(out, basic_dir, n_jobs):
    """Every file of every job of the sweep in ``out`` as the basic launcher wrote it in ``basic_dir``: the
    .hydra snapshot (but the launcher's own lines), run.json (but wall time; folders as SWEEP), summary.parquet."""
    jobs = sorted(p.name for p in basic_dir.iterdir() if p.is_dir() and p.name != "collected")
    assert sorted(p.name for p in out.iterdir() if p.is_dir() and p.name != "collected") == jobs and len(jobs) == n_jobs
    for job in jobs:
        for name in ("config.yaml", "overrides.yaml", "hydra.yaml"):
            mine, basic = ([line for line in (root / job / ".hydra" / name).read_text().replace(str(root), "SWEEP").splitlines()
                            if not LAUNCHER_LINES.match(line)] for root in (out, basic_dir))
            assert mine == basic, (job, name)
        mine, basic = (json.loads((root / job / "run.json").read_text().replace(str(root), "SWEEP")) for root in (out, basic_dir))
        assert mine.pop("wall_time_s") > 0 and basic.pop("wall_time_s") > 0 and mine == basic
        pd.testing.assert_frame_equal(pd.read_parquet(out / job / "summary.parquet"),
                                      pd.read_parquet(basic_dir / job / "summary.parquet"), check_exact=True)


def test_flexilc_launcher_writes_the_basic_launchers_job_folders(tmp_path, basic_dir):
    """The 4-job sweep (one job diverges) on 2 workers: every job folder as the basic launcher's."""
    out, res = sweep(tmp_path, "hydra/launcher=flexilc", "hydra.launcher.n_jobs=2")
    check(out, res)
    assert_same_job_folders(out, basic_dir, 4)


def test_a_16_job_sweep_of_four_learners_is_the_basic_launchers_job_by_job(tmp_path):
    """Issue 19's sweep, shortened to 16 jobs of 3 trials: four learners (the paper's two laws and the pd_q
    pair, two kinds of learner) by four seeds of the disturbance scenario's noise, through the flexilc launcher
    (a child process, its default workers) and the basic one (this process): every job folder the same, and
    ``flexilc collect`` of both the same summary.parquet and jobs.parquet (but each job's folder and wall time)."""
    args = ["run", "-m", "learner=first_order,third_order,pd_q_first,pd_q_third", "seed=range(4)", "scenario=disturbance",
            "trials=3", "output.rerun=false", "output.histories=summary", "output.progress=never"]
    basic, mine = tmp_path / "basic", tmp_path / "flexilc"
    res = cli_result(None, *args, f"hydra.sweep.dir={basic}")
    assert res.returncode == 0 and "16 jobs: 16 complete" in res.stderr, res.stderr
    res = subprocess.run(["flexilc", *args, "hydra/launcher=flexilc", f"hydra.sweep.dir={mine}"], capture_output=True,
                         text=True, timeout=600)
    assert res.returncode == 0 and "16 jobs: 16 complete" in res.stderr, res.stderr
    assert_same_job_folders(mine, basic, 16)
    for out in (mine, basic):  # the figures are the 4-job tests' (check); here the tables alone
        assert cli_result(None, "collect", out, "--no-figures").returncode == 0
    (jobs_mine, summary_mine), (jobs_basic, summary_basic) = (
        (pd.read_parquet(out / "collected" / "jobs.parquet"), pd.read_parquet(out / "collected" / "summary.parquet"))
        for out in (mine, basic))
    assert sorted(set(jobs_mine.learner)) == ["first_order", "pd_q_first", "pd_q_third", "third_order"]
    assert len(summary_mine) == 16 * 3 * 2 and summary_mine.max_abs_e_q.nunique() > 16  # seeds and learners differ
    pd.testing.assert_frame_equal(summary_mine, summary_basic, check_exact=True)
    kept = [c for c in jobs_mine.columns if c not in ("dir", "wall_time_s")]
    pd.testing.assert_frame_equal(jobs_mine[kept], jobs_basic[kept], check_exact=True)


def test_submitit_slurm_composes_its_job_settings(capsys):
    res = cli_result(capsys, "run", "hydra/launcher=submitit_slurm", "hydra.launcher.partition=cpu",
                     "hydra.launcher.timeout_min=30", "--cfg", "hydra", "--package", "hydra.launcher")
    assert res.returncode == 0, res.stderr
    assert "_target_: hydra_plugins.hydra_submitit_launcher.submitit_launcher.SlurmLauncher" in res.stdout
    assert "partition: cpu" in res.stdout and "timeout_min: 30" in res.stdout


@pytest.mark.slow
def test_ray_launcher_runs_a_sweep_on_a_local_ray_instance(tmp_path, basic_result):
    import hydra_plugins.hydra_ray_launcher  # noqa: F401  (the ray extra: pip install -e ".[ray]")
    out, res = sweep(tmp_path, "hydra/launcher=ray", "+hydra.launcher.ray.init.num_cpus=2")
    pd.testing.assert_series_equal(check(out, res), basic_result, check_exact=True)

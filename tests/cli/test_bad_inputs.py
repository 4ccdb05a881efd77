"""A battery of bad inputs across the commands: each gives exit 2 (3 for divergence) and one line, never a traceback.

(`flexilc learn-step`'s bad measured files are in tests/apps/test_learn_step.py; one case through the
installed console script in tests/cli/test_run.py.)
"""

import json
import shutil
from pathlib import Path

import pytest

from tests.helpers.cli import cli

pytestmark = pytest.mark.e2e  # each case runs a flexilc command through its entry point (Typer and Hydra)

RUN = [  # (overrides, words the one line must contain)
    (["lerner=third_order"], "did you mean `learner`"),
    (["learner.ordr=3"], "did you mean `learner.order`"),
    (["expriment=sec6_1_nominal_pd_q_first"], "did you mean `experiment`"),
    (["experiment=no_such_preset"], "no_such_preset"),
    (["hydra.run.dir=/dev/null/x"], "/dev/null/x"),
    (["learner=pd_q_first", "learner.q_filter.order=0"], "learner.q_filter.order"),
    (["learner=pd_q_first", "learner.q_filter.order=13"], "learner.q_filter.order must be in 1"),
    (["learner=pd_q_first", "learner.q_filter.cutoff_hz=600"], "learner.q_filter.cutoff_hz"),
    (["learner.lead=100000"], "learner.lead"),
    (["sim.dt=1e-9"], "GiB of memory"),
    (["sim.memory_budget_gb=0"], "sim.memory_budget_gb"),
    (["sim.T=-1"], "sim.T"),
    (["sim.q_bound=0"], "sim.q_bound"),
    (["scenario.delta=[1,2,3]"], "scenario.delta"),
    (["scenario.noise.q=-1"], "scenario.noise.q"),
    (["scenario.delta=[[1,2]]"], "scenario.delta must be a flat list of numbers"),
    (["+scenario.plant_factors.m3=2"], "m3"),
    (["plant.model=urdf"], "plant.m1 is not a parameter of plant.model=urdf"),
    (["plant=planar_chain", "plant.n=0"], "plant.n"),
    (["plant=planar_chain", "plant.m1=1"], "plant.m1 is not a parameter of plant.model=planar_chain"),
    (["plant=urdf_ur5", "plant.robot=no_such_robot"], "no_such_robot"),
    (["plant=urdf_ur5"], "reference.q0 has 2 entries"),
    (["reference.omega=0"], "reference.omega"),
    (["feedback.law=pid"], "feedback.law"),
    (["feedback.k1=[1,2,3]"], "feedback.k1"),
    (["output.progress=sometimes"], "output.progress"),
    (["output.histories=some"], "output.histories must be one of all, last, summary, got 'some'"),
    (["-m", "--cfg", "job"], "-m and --cfg do not go together"),
    (["learner.B=[[1,2,3]]"], "learner.B"),
    (["learner._target_=no.such.Class"], "no.such.Class"),
    (["seed=-1"], "seed"),
    (["trails=3"], "trails"),
    (["trials=abc"], "abc"),
    (["trials=0"], "trials"),
    (["plant.m1=-0.5"], "plant.m1"),
    (["plant.K=[1000,-5]"], "plant.K[1]"),
    (["+plant.m3=1"], "plant.m3"),
    (["sim.dt=-0.001"], "sim.dt"),
    (["sim.dt=3.0"], "sim.dt"),
    (["learner.order=2"], "learner.A"),
    (["learner.kind=newton"], "learner.kind"),
    # issue 20, items 8 and 9: each line as the user now reads it
    (["sim.dt=1"], "sim.dt = 1 s is beyond the RK4 stability limit of this closed loop, 0.0326 s (its fastest mode "
                   "is 89.95 rad/s); sim.dt is in seconds: did you mean 0.001?"),
    (["sim.dt=0.0375"], "sim.dt = 0.0375 s is beyond the RK4 stability limit"),
    (["reference.q_final=[90,45]"], "reference.q_final, joint 1: |q| = 90 beyond sim.q_bound = 20 rad (degrees instead of rad?)"),
    (["reference.q0=[-90,170]"], "reference.q0, joint 2: |q| = 170 beyond sim.q_bound = 20 rad (degrees instead of rad?)"),
    (["plant=planar_chain", "plant.m=[1.0,0.8,0.4]"],
     "plant.m has 3 entries but plant.n = 2: give one number or 2 (one per joint), got [1.0, 0.8, 0.4]"),
    (["--trials", "10"], "--trials is not an option: overrides are key=value, write trials=10"),
    (["--trial=10"], "write trials=10"),
    (["learner=third_ordr"], "learner has no option 'third_ordr' (did you mean `learner=third_order`?)"),
    (["trial=10"], "flexilc: error: unknown config key trial (did you mean `trials`?)"),
]


@pytest.mark.parametrize("overrides,words", RUN, ids=[" ".join(o) for o, _ in RUN])
def test_bad_run_inputs(capsys, tmp_path, overrides, words):
    out = [] if any(o.startswith("hydra.run.dir") for o in overrides) else [f"hydra.run.dir={tmp_path / 'r'}"]
    code, err = cli(capsys, "run", *overrides, *out)
    lines = err.strip().splitlines()
    assert code == 2 and len(lines) == 1 and words in lines[0] and "Traceback" not in err, err
    assert "To append to your config use" not in err and "full_key" not in err and "np.float64" not in err


WARN = [  # (overrides, the one warning line): the run completes (exit 0)
    (["learner=norm_optimal", "learner.B=[1]"],
     "flexilc: warning: learner.kind=norm_optimal ignores learner.B (it reads q_filter, w_e, w_dv, linearize, gain, "
     "constraints)"),
    (["learner=third_order", "learner.kind=gradient"],
     "flexilc: warning: learner.kind=gradient ignores learner.order, learner.A, learner.B (it reads q_filter, w_e, beta, "
     "linearize, gain, constraints)"),
]


@pytest.mark.parametrize("overrides,line", WARN, ids=[" ".join(o) for o, _ in WARN])
def test_questionable_run_inputs_warn_in_one_line(capsys, tmp_path, overrides, line):
    code, err = cli(capsys, "run", *overrides, "trials=1", "output.rerun=false", "output.progress=never",
                    f"hydra.run.dir={tmp_path / 'r'}")
    assert code == 0 and err.strip().splitlines() == [line], err
    assert json.loads((tmp_path / "r" / "run.json").read_text())["warnings"] == [line.removeprefix("flexilc: warning: ")]


@pytest.fixture(scope="module")
def saved_runs(tmp_path_factory):
    """The folder of `flexilc run trials=2 EXTRA...` for a tuple EXTRA, run once per EXTRA and worker: most cases
    read the same 2-trial run, or damage a copy of it."""
    made, root = {}, tmp_path_factory.mktemp("saved")

    def run(extra):
        if extra not in made:
            made[extra] = root / f"run_{len(made)}"
            code, err = cli(None, "run", "trials=2", f"hydra.run.dir={made[extra]}", *extra)
            assert code in (0, 3), err
        return made[extra]
    return run


@pytest.fixture
def saved(saved_runs, tmp_path):
    """``saved(name="run", *extra)``: a copy in ``tmp_path / name`` of the saved run of `flexilc run trials=2 EXTRA...`."""
    return lambda name="run", *extra: Path(shutil.copytree(saved_runs(extra), tmp_path / name))


def case_corrupt_parquet(saved, tmp_path):
    run = saved()
    (run / "errors.parquet").write_bytes(b"PAR1 garbage")
    return ["figures", run], "errors.parquet is not readable Parquet"


def case_foreign_parquet(saved, tmp_path):
    import pandas as pd
    run = saved()
    pd.DataFrame({"a": [1]}).to_parquet(run / "summary.parquet")
    return ["figures", run], "summary.parquet: column 'trial' is missing"


def case_garbage_run_json(saved, tmp_path):
    run = saved()
    (run / "run.json").write_text("{not json")
    return ["figures", run], "unreadable run.json"


def case_foreign_run_json(saved, tmp_path):
    run = saved()
    (run / "run.json").write_text(json.dumps([1, 2]))
    return ["figures", run], "not a flexilc run record"


def case_figures_nothing_there(saved, tmp_path):
    (tmp_path / "empty").mkdir()
    return ["figures", tmp_path / "empty"], "no complete saved run"


def case_figures_no_such_dir(saved, tmp_path):
    return ["figures", tmp_path / "nope"], "no such directory"


def case_figures_out_is_a_file(saved, tmp_path):
    run = saved()
    (tmp_path / "file").write_text("x")
    return ["figures", run, "--out", tmp_path / "file"], "File exists"


def case_figures_diverged_in_trial_1(saved, tmp_path):
    run = saved("div", "feedback=paper_literal")
    return ["figures", run], "diverged"


def case_view_truncated(saved, tmp_path):
    run = saved()
    data = (run / "run.rrd").read_bytes()
    (tmp_path / "cut.rrd").write_bytes(data[: len(data) // 2])
    return ["view", tmp_path / "cut.rrd"], "not a complete Rerun recording"


def case_view_run_json(saved, tmp_path):
    run = saved()
    return ["view", run / "run.json"], "not a Rerun recording"


def case_view_incomplete_run(saved, tmp_path):
    run = saved()
    info = json.loads((run / "run.json").read_text())
    (run / "run.json").write_text(json.dumps({**info, "status": "running"}))
    return ["view", run], "status running"


def case_view_no_recording(saved, tmp_path):
    run = saved("norrd", "output.rerun=false")
    return ["view", run], "no Rerun recording"


def case_view_bad_tab(saved, tmp_path):
    run = saved()
    return ["view", run, "--screenshot", tmp_path / "x.png", "--tab", "nope"], "unknown tab"


def case_view_missing(saved, tmp_path):
    return ["view", tmp_path / "nope"], "no such file or directory"


def case_bench_diverging(saved, tmp_path):
    return ["bench", "feedback=paper_literal"], "diverged"


def case_bench_misspelt(saved, tmp_path):
    return ["bench", "lerner=x"], "did you mean `learner`"


def case_bench_bad_type(saved, tmp_path):
    return ["bench", "sim.dt=abc"], "sim.dt"


def case_analyze_memory(saved, tmp_path):
    """30 trials of 3001 samples × 2 joints (about 45 MB) against a budget of 21 MB, which a streamed run
    (12 MB) fits: refused before the analysis."""
    return (["analyze", "learner=pd_q_first", "sim.memory_budget_gb=0.02", f"hydra.run.dir={tmp_path / 'a'}"],
            "the analysis on 3001 samples would need")


def case_analyze_unknown_learner(saved, tmp_path):
    return ["analyze", "learner=fourth_order", f"hydra.run.dir={tmp_path / 'a'}"], "fourth_order"


def case_analyze_diverging(saved, tmp_path):
    return ["analyze", "feedback=paper_literal", f"hydra.run.dir={tmp_path / 'a'}"], "diverged"


def case_reproduce_learner(saved, tmp_path):
    return ["reproduce", "--out", tmp_path / "r", "learner=first_order"], "would change that"


def case_reproduce_experiment(saved, tmp_path):
    return ["reproduce", "--out", tmp_path / "r", "experiment=sec6_1_nominal_pd_q_first"], "would change that"


def case_reproduce_few_trials(saved, tmp_path):
    return ["reproduce", "--out", tmp_path / "r", "trials=2"], "means nothing"


def case_run_into_a_used_dir(saved, tmp_path):
    run = saved()
    return ["run", "trials=3", f"hydra.run.dir={run}"], "holds another run"


def case_learn_step_bad_out(saved, tmp_path):
    return ["learn-step", "--state", tmp_path / "s", "--out", tmp_path / "v.xlsx"], "unknown format"


def case_reproduce_summary_only(saved, tmp_path):
    return ["reproduce", "--out", tmp_path / "r", "output.histories=summary"], "would drop them"


def case_collect_not_a_sweep(saved, tmp_path):
    return ["collect", tmp_path], "is not a sweep directory"


def case_collect_missing_dir(saved, tmp_path):
    return ["collect", tmp_path / "nope"], "no such directory"


def case_sweep_with_a_bad_value_in_job_1(saved, tmp_path):
    return ["run", "-m", "trials=5,0", "output.rerun=false", f"hydra.sweep.dir={tmp_path / 's'}"], \
        "flexilc: error: job 1 (trials=0 output.rerun=False): trials must be ≥ 1, got 0"


def case_sweep_with_a_step_in_ms(saved, tmp_path):
    return ["run", "-m", "sim.dt=0.001,1", "output.rerun=false", f"hydra.sweep.dir={tmp_path / 's'}"], \
        "did you mean 0.001?"


def case_tune_unknown_study(saved, tmp_path):
    return ["tune", "pd_q_frist_disturbance"], "no tuning study 'pd_q_frist_disturbance'"


def case_tune_bad_storage(saved, tmp_path):
    return ["tune", "pd_q_first_disturbance", "--budget", "2", "--storage", "foo://bar", "--out", tmp_path / "p"], \
        "--storage 'foo://bar' is not a storage Optuna can open"


OTHER = [f for name, f in sorted(globals().items()) if name.startswith("case_")]


@pytest.mark.parametrize("case", OTHER, ids=[f.__name__[5:] for f in OTHER])
def test_bad_inputs_to_other_commands(capsys, tmp_path, saved, case):
    args, words = case(saved, tmp_path)
    code, err = cli(capsys, *args)
    lines = err.strip().splitlines()
    expected = 3 if words == "diverged" else 2
    assert code == expected and len(lines) == 1 and words in lines[0] and "Traceback" not in err, (code, err)


def test_the_battery_has_at_least_40_cases():
    assert len(RUN) + len(OTHER) >= 40

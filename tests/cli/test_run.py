"""`flexilc run` end to end through real Typer and Hydra (marked e2e): in this process (:func:`tests.helpers.cli.cli_result`),
and, where the child process is the point (the installed console script, concurrent runs), as one; and the closing
lines it prints."""

import json
import subprocess
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from tests.helpers.cli import cli_result

e2e = pytest.mark.e2e  # through the entry point, in this process or as the installed console script in a child process


def flexilc(*args, cwd=None):
    return subprocess.run(["flexilc", *args], capture_output=True, text=True, cwd=cwd, timeout=300)


@e2e
def test_run_writes_histories_snapshot_and_run_info(tmp_path):
    out = tmp_path / "run"
    res = flexilc("run", "scenario=disturbance", "learner=third_order", "trials=3", f"hydra.run.dir={out}")
    assert res.returncode == 0, res.stderr
    info = json.loads((out / "run.json").read_text())
    assert info["status"] == "complete" and info["trials_completed"] == 3
    assert info["learner"] == "third_order" and info["scenario"] == "disturbance"
    assert info["versions"]["numpy"] and info["wall_time_s"] > 0
    assert (out / ".hydra" / "config.yaml").exists() and (out / ".hydra" / "overrides.yaml").exists()
    df = pd.read_parquet(out / "errors.parquet")
    assert set(df.trial) == {1, 2, 3} and set(df.joint) == {1, 2} and df.k.max() == 3000
    assert (df.learner == "third_order").all() and (df.seed == 0).all()
    summary = pd.read_parquet(out / "summary.parquet")
    last = summary[summary.trial == 3].sort_values("joint").max_abs_e_q.to_numpy()
    assert last.tolist() == pytest.approx(info["max_abs_e_q_last"])
    assert (out / "run.rrd").stat().st_size > 0
    assert not (out / "flexilc.log").exists()   # Hydra's job log would stay empty (conf/config.yaml)


@e2e
def test_a_bad_input_through_the_console_script_exits_2_with_one_line_naming_it(tmp_path):
    """The installed script's path for a user mistake (the battery of them runs in this process:
    tests/cli/test_bad_inputs.py)."""
    res = flexilc("run", "learner=fourth_order", f"hydra.run.dir={tmp_path / 'bad'}")
    assert res.returncode == 2
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and "learner has no option 'fourth_order'" in lines[0] and "Traceback" not in res.stderr, res.stderr


def closing(res):
    return [line for line in res.stdout.splitlines() if not line.startswith("[")]  # without Hydra's log lines


@e2e
def test_a_run_ends_saying_how_the_error_went_why_and_where_to_look(capsys, tmp_path):
    """The paper's law on the default arm: max|e_q| grows from trial 1; the closing lines say so, per joint
    with the ratio (as summary.parquet has it), point to the README section that explains it and to a
    learner that converges, and name the two commands that look at the run, which work on it."""
    from flexilc.cli.run_job import WHY_SECTION
    out = tmp_path / "run"
    res = cli_result(capsys, "run", "trials=3", "output.progress=never", f"hydra.run.dir={out}")
    assert res.returncode == 0, res.stderr
    lines = closing(res)
    summary = pd.read_parquet(out / "summary.parquet").sort_values(["trial", "joint"])
    first, last = (summary[summary.trial == k].max_abs_e_q.to_numpy() for k in (1, 3))
    assert last[0] > first[0] and last[1] > first[1]  # the paper's law: the error grows
    assert lines == [
        f"flexilc: third_order/nominal: 3 trials complete -> {out}",
        f"  max|e_q| from trial 1 to 3: joint 1 {first[0]:.4g} -> {last[0]:.4g} rad (×{last[0] / first[0]:.3g}), "
        f"joint 2 {first[1]:.4g} -> {last[1]:.4g} rad (×{last[1] / first[1]:.3g}): the error grew",
        f"  the paper's laws make the error grow on this arm: README, section \"{WHY_SECTION}\"; learner=pd_q_first converges",
        f"  look at it: flexilc figures {out}, flexilc view {out}",
    ]
    readme = (Path(__file__).resolve().parents[2] / "README.md").read_text()
    assert f"\n## {WHY_SECTION}\n" in readme and "Why the paper's laws fail on this plant" in readme
    figures_command = lines[-1].removeprefix("  look at it: ").split(", ")[0]  # flexilc figures OUT
    figures = cli_result(capsys, *figures_command.split()[1:])
    assert figures.returncode == 0 and (out / "figures").is_dir(), figures.stderr


@e2e
def test_a_falling_error_is_said_so_and_quiet_keeps_one_line(capsys, tmp_path):
    res = cli_result(capsys, "run", "learner=pd_q_first", "trials=3", "output.rerun=false", f"hydra.run.dir={tmp_path / 'a'}")
    assert res.returncode == 0, res.stderr
    lines = closing(res)
    assert len(lines) == 3 and lines[1].endswith(": the error fell") and "README" not in res.stdout
    assert lines[2] == f"  look at it: flexilc figures {tmp_path / 'a'}"  # no run.rrd: no `flexilc view`
    res = cli_result(capsys, "run", "--quiet", "learner=pd_q_first", "trials=3", "output.rerun=false",
                     f"hydra.run.dir={tmp_path / 'b'}")
    assert res.returncode == 0, res.stderr
    last = json.loads((tmp_path / "b" / "run.json").read_text())["max_abs_e_q_last"]
    assert closing(res) == [f"flexilc: pd_q_first/nominal: 3 trials complete, max|e_q| at trial 3 = "
                            f"{np.array2string(np.array(last), precision=4)} rad -> {tmp_path / 'b'}"]


def test_the_verdict_names_the_joints_that_grew():
    from flexilc.cli.run_job import closing_lines
    info = {"learner": "pd_q_first", "scenario": "nominal", "trials_completed": 5, "max_abs_e_q_last": [0.1, 0.3]}
    lines = closing_lines(info, np.array([0.2, 0.2]), Path("D"), rerun=False)
    assert lines[1].endswith("joint 1 0.2 -> 0.1 rad (×0.5), joint 2 0.2 -> 0.3 rad (×1.5): the error grew on joint 2 "
                             "and fell on the others")
    assert lines[2].endswith("learner=norm_optimal converges")  # not the run's own learner
    one = closing_lines({**info, "trials_completed": 1}, np.array([0.1, 0.3]), Path("D"), rerun=True)
    assert one == ["flexilc: pd_q_first/nominal: 1 trial complete -> D", "  max|e_q| at trial 1: joint 1 0.1 rad, "
                   "joint 2 0.3 rad", "  look at it: flexilc figures D, flexilc view D"]


@e2e
def test_paper_literal_feedback_diverges_with_status_3(capsys, tmp_path):
    out = tmp_path / "div"
    res = cli_result(capsys, "run", "feedback=paper_literal", f"hydra.run.dir={out}")
    assert res.returncode == 3
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and "diverged" in lines[0] and "trial 1" in lines[0], res.stderr
    info = json.loads((out / "run.json").read_text())
    assert info["status"] == "diverged" and info["diverged_trial"] == 1 and 0 < info["diverged_t"] < 3
    assert info["trials_completed"] == 0


@e2e
def test_cfg_job_prints_the_config_without_running(capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    res = cli_result(capsys, "run", "--cfg", "job", "learner=first_order")
    assert res.returncode == 0 and "name: first_order" in res.stdout
    assert not (tmp_path / "outputs").exists()


@e2e
def test_default_run_lands_in_outputs(capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    res = cli_result(capsys, "run", "trials=1", "output.rerun=false")
    assert res.returncode == 0, res.stderr
    runs = list((tmp_path / "outputs" / "runs").iterdir())
    assert len(runs) == 1 and (runs[0] / "errors.parquet").exists()


@e2e
def test_two_runs_started_together_get_their_own_folders(tmp_path):
    """Run folders carry microseconds: two runs in the same second no longer share (and lose) one."""
    args = ["flexilc", "run", "output.rerun=false", "output.progress=never"]
    procs = [subprocess.Popen([*args, f"trials={k}"], cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
             for k in (1, 2)]
    assert all(p.wait(timeout=300) == 0 for p in procs)
    runs = sorted((tmp_path / "outputs" / "runs").iterdir())
    assert len(runs) == 2
    assert sorted(len(pd.read_parquet(r / "summary.parquet")) for r in runs) == [2, 4]  # 1 and 2 trials x 2 joints


@e2e
def test_multirun_writes_six_result_sets(capsys, tmp_path):
    sweep = tmp_path / "sweep"
    res = cli_result(capsys, "run", "-m", "learner=first_order,third_order", "scenario=nominal,initial_error,disturbance",
                  "trials=2", "output.rerun=false", f"hydra.sweep.dir={sweep}")
    assert res.returncode == 0, res.stderr
    dirs = sorted(p for p in sweep.iterdir() if p.is_dir())
    assert len(dirs) == 6
    seen = set()
    for d in dirs:
        info = json.loads((d / "run.json").read_text())
        assert info["status"] == "complete"
        seen.add((info["learner"], info["scenario"]))
        assert pd.read_parquet(d / "errors.parquet").trial.max() == 2
    assert len(seen) == 6 and (sweep / "multirun.yaml").exists()
    assert len(closing(res)) == 6 and all(" trials complete, max|e_q| at trial 2 = " in line for line in closing(res))


@e2e
def test_a_q_filter_that_was_unstable_in_transfer_function_form_now_runs(capsys, tmp_path):
    """Order 6 at 0.4 Hz had a (b, a) pole of modulus 1.0017; in second-order sections it is a sound filter."""
    res = cli_result(capsys, "run", "learner=pd_q_first", "learner.q_filter.order=6", "learner.q_filter.cutoff_hz=0.4",
                  "trials=5", "output.rerun=false", f"hydra.run.dir={tmp_path}")
    assert res.returncode == 0, res.stderr
    summary = pd.read_parquet(tmp_path / "summary.parquet")
    peak = summary.groupby("trial").max_abs_e_q.max()
    assert np.isfinite(peak).all() and peak.iloc[-1] < peak.iloc[0]


@e2e
def test_bench_on_a_diverging_loop_exits_3_not_nan(capsys):
    res = cli_result(capsys, "bench", "--repeats", "5", "feedback=paper_literal")
    assert res.returncode == 3 and res.stdout == "" and "diverged" in res.stderr
    assert len(res.stderr.strip().splitlines()) == 1


@e2e
def test_eq9_violation_is_a_warning_in_stderr_and_run_json(capsys, tmp_path):
    out = tmp_path / "eq9"
    res = cli_result(capsys, "run", "learner=first_order", "learner.A=[0.95]", "trials=2", "output.rerun=false",
                  f"hydra.run.dir={out}")
    assert res.returncode == 0, res.stderr
    assert "eq. 9 does not hold" in res.stderr
    assert "eq. 9" in json.loads((out / "run.json").read_text())["warnings"][0]


@e2e
def test_same_config_and_seed_give_bit_identical_parquet_under_streaming(capsys, tmp_path):
    """20 trials with noise cross a row-group boundary (16 trials); both files read back equal, bit for bit."""
    for name in ("a", "b"):
        res = cli_result(capsys, "run", "scenario=disturbance", "learner=pd_q_first", "trials=20", "output.rerun=false",
                      f"hydra.run.dir={tmp_path / name}")
        assert res.returncode == 0, res.stderr
    for table in ("errors.parquet", "summary.parquet"):
        a, b = pd.read_parquet(tmp_path / "a" / table), pd.read_parquet(tmp_path / "b" / table)
        pd.testing.assert_frame_equal(a, b, check_exact=True)
    assert pd.read_parquet(tmp_path / "a" / "errors.parquet").trial.nunique() == 20


@e2e
@pytest.mark.parametrize("level,errors_figure", [("summary", False), ("last", True)])
def test_figures_follow_the_output_level(capsys, tmp_path, level, errors_figure):
    run = tmp_path / "run"
    res = cli_result(capsys, "run", "learner=first_order", "trials=3", f"output.histories={level}", "output.rerun=false",
                  f"hydra.run.dir={run}")
    assert res.returncode == 0, res.stderr
    assert json.loads((run / "run.json").read_text())["histories"] == level
    assert (run / "errors.parquet").exists() == errors_figure
    res = cli_result(capsys, "figures", str(run), "--out", str(tmp_path / "fig"))
    assert res.returncode == 0, res.stderr
    names = {p.name for p in (tmp_path / "fig").iterdir()}
    assert "convergence_nominal_first_order.png" in names  # the only one of its family: named after it
    assert ("errors_nominal_first_order.png" in names) == errors_figure

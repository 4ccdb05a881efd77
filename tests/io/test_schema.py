"""Every file flexilc reads back is checked against the schema flexilc.io.schema declares: a damaged
file is one line naming it and its first missing or mistyped column, exit 2, never a traceback;
a correct one reads as before."""

import shutil
import subprocess
from types import SimpleNamespace

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from flexilc.apps.collect import collect
from flexilc.experiment.experiment import Experiment
from flexilc.io.measured import read_measured
from flexilc.io.parquet import read_errors, read_summary
from flexilc.io.schema import COLLECTED_SUMMARY, ERRORS, JOBS, SUMMARY, DamagedFileError, check_columns, collected, read_table
from flexilc.plots.sweep import render_sweep
from tests.helpers.cli import cli, cli_result

pytestmark = pytest.mark.e2e  # a real sweep (the module fixture) and the commands that read it back

DAMAGES = ("renamed", "wrong_type", "missing_key")


@pytest.fixture(scope="module")
def good(tmp_path_factory):
    """A real two-job sweep (two trials each), its collected dataset, and a measured trial in both formats."""
    root = tmp_path_factory.mktemp("schema")
    sweep = root / "sweep"
    res = cli_result(None, "run", "-m", "learner=pd_q_first", "seed=0,1", "trials=2", "output.rerun=false",
                     "output.progress=never", f"hydra.sweep.dir={sweep}")
    assert res.returncode == 0, res.stderr
    collect(sweep, histories=True, figures=False)
    exp = Experiment.from_overrides("learner=first_order")
    grid = exp.nominal.grid
    t = np.repeat(grid.t, 2)
    trial = pd.DataFrame({"t": t, "joint": np.tile([1, 2], grid.n_samples), "q": 0.01 * np.sin(t), "v": 0.0})
    trial.to_parquet(root / "trial.parquet", index=False)
    trial.to_csv(root / "trial.csv", index=False)
    return SimpleNamespace(root=root, sweep=sweep, run=sorted(sweep.glob("0_*"))[0], grid=grid,
                           q_bound=exp.nominal.q_bound, derive=dict(exp.config.measured.derive))


def damage_parquet(path, how, column, key):
    """Rewrite ``path`` with ``column`` renamed to ``<column>_rad``, or cast to text, or ``key`` dropped."""
    table = pq.read_table(path)
    if how == "renamed":
        table = table.rename_columns([f"{c}_rad" if c == column else c for c in table.column_names])
    elif how == "wrong_type":
        i = table.column_names.index(column)
        table = table.set_column(i, column, table.column(column).cast(pa.string()))
    else:
        table = table.drop_columns([key])
    pq.write_table(table, path)


def expected(how, column, key, label="run key"):
    return {"renamed": f"column {column!r} is missing, found '{column}_rad' instead",
            "wrong_type": f"column {column!r} is string, ", "missing_key": f"{label} {key!r} is missing"}[how]


def one_line(err):
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    return lines[0]


@pytest.mark.parametrize("how", DAMAGES)
@pytest.mark.parametrize(("name", "column"), [("errors.parquet", "e_q"), ("summary.parquet", "max_abs_e_q")])
def test_figures_on_a_damaged_run_file_is_one_line_naming_file_and_column(capsys, tmp_path, good, name, column, how):
    run = shutil.copytree(good.run, tmp_path / "run")
    damage_parquet(run / name, how, column, "seed")
    code, err = cli(capsys, "figures", run)
    line = one_line(err)
    assert code == 2 and str(run) in line and f"{name}: {expected(how, column, 'seed')}" in line, line
    assert not (run / "figures").exists()


@pytest.mark.parametrize("how", DAMAGES)
@pytest.mark.parametrize("suffix", [".parquet", ".csv"])
def test_learn_step_on_a_damaged_measured_trial_is_one_line_naming_file_and_column(capsys, tmp_path, good, suffix,
                                                                                   how):
    data = tmp_path / f"trial{suffix}"
    if suffix == ".parquet":
        shutil.copy(good.root / data.name, data)
        damage_parquet(data, how, "q", "joint")
        want = expected(how, "q", "joint", label="column")
    else:  # a CSV has no types: a cell that is not a number is the wrong type, named with its row
        frame = pd.read_csv(good.root / data.name)
        frame = {"renamed": lambda f: f.rename(columns={"q": "q_rad"}),
                 "wrong_type": lambda f: f.astype({"q": object}).assign(q=lambda g: g.q.where(g.index != 7, "12 deg")),
                 "missing_key": lambda f: f.drop(columns="joint")}[how](frame)
        frame.to_csv(data, index=False)
        want = {"wrong_type": "column 'q', row 7: '12 deg', not a finite number"}.get(how) or expected(
            how, "q", "joint", label="column")
    code, err = cli(capsys, "learn-step", "--new", "--data", data, "--state", tmp_path / "state", "--out",
                    tmp_path / "v.csv", "learner=first_order", "output.rerun=false")
    line = one_line(err)
    assert code == 2 and f"{data}: {want}" in line, line
    assert not (tmp_path / "v.csv").exists()


@pytest.mark.parametrize("how", DAMAGES)
@pytest.mark.parametrize(("name", "column"), [("errors.parquet", "e_q"), ("summary.parquet", "max_abs_e_q")])
def test_collect_lists_a_job_with_a_damaged_file_as_unreadable_in_one_line(capsys, tmp_path, good, name, column,
                                                                          how):
    """collect reads what it can of a sweep: the damaged job is listed, the other one is collected."""
    sweep = shutil.copytree(good.sweep, tmp_path / "sweep", ignore=shutil.ignore_patterns("collected"))
    job = sorted(sweep.glob("1_*"))[0]
    damage_parquet(job / name, how, column, "seed")
    code, err = cli(capsys, "collect", sweep, "--no-figures")
    line = one_line(err)
    assert code == 0 and line.startswith(f"flexilc: job 1 unreadable: {name}: {expected(how, column, 'seed')}"), line
    jobs = pd.read_parquet(sweep / "collected" / "jobs.parquet")
    assert list(jobs.status) == ["complete", "unreadable"]
    assert set(pd.read_parquet(sweep / "collected" / "summary.parquet").job) == {0}


@pytest.mark.parametrize("how", DAMAGES)
@pytest.mark.parametrize(("name", "column", "kind"), [("jobs.parquet", "final_max_abs_e_q", JOBS),
                                                      ("summary.parquet", "max_abs_e_q", COLLECTED_SUMMARY)])
def test_sweep_figures_refuse_a_damaged_collected_file_naming_file_and_column(tmp_path, good, name, column, kind, how):
    """No command reads a collected dataset back but collect itself (its figures); that reader checks too."""
    files = {f: shutil.copy(good.sweep / "collected" / f, tmp_path / f) for f in ("jobs.parquet", "summary.parquet")}
    damage_parquet(files[name], how, column, "job")
    with pytest.raises(DamagedFileError) as exc:
        render_sweep(files["jobs.parquet"], files["summary.parquet"], ["seed"], tmp_path / "figures")
    assert str(exc.value) == f"{files[name]}: {exc.value.problem}" and "\n" not in str(exc.value)
    assert exc.value.problem.startswith(expected(how, column, "job")) and kind.what in exc.value.problem


def test_correct_files_read_back_unchanged_and_as_declared(good):
    for name, kind in (("errors.parquet", ERRORS), ("summary.parquet", SUMMARY)):  # the writer casts to the schema
        written = pq.read_schema(good.run / name)
        assert [(f.name, f.type, f.metadata) for f in written] == [(f.name, f.type, f.metadata) for f in kind.schema]
    pd.testing.assert_frame_equal(read_errors(good.run), pd.read_parquet(good.run / "errors.parquet"))
    pd.testing.assert_frame_equal(read_summary(good.run), pd.read_parquet(good.run / "summary.parquet"))
    out = good.sweep / "collected"
    for name, kind in (("jobs.parquet", JOBS), ("summary.parquet", COLLECTED_SUMMARY),
                       ("errors.parquet", collected(ERRORS))):
        table = read_table(out / name, kind)  # the collected tables hold exactly the declared columns and types
        assert table.schema.names == kind.schema.names and table.schema.types == kind.schema.types, name
    assert len(render_sweep(out / "jobs.parquet", out / "summary.parquet", ["seed"], good.root / "figures")) == 4
    trials = [read_measured(good.root / f"trial{s}", good.grid, 2, good.q_bound, good.derive) for s in (".parquet", ".csv")]
    np.testing.assert_array_equal(trials[0].q, trials[1].q)
    np.testing.assert_array_equal(trials[0].q[:, 0], 0.01 * np.sin(good.grid.t))


def test_other_writers_widths_and_plain_text_are_accepted(good, tmp_path):
    """What pandas, polars or DuckDB write for the same data: int64 for int32, float32, plain strings, extra columns."""
    table = pq.read_table(good.run / "summary.parquet")
    wide = pa.table({"trial": table.column("trial").cast(pa.int64()), "joint": table.column("joint").cast(pa.uint8()),
                     **{c: table.column(c).cast(pa.float32()) for c in table.column_names[2:8]},
                     "learner": table.column("learner").cast(pa.large_string()),
                     "scenario": table.column("scenario").cast(pa.string()), "seed": table.column("seed"),
                     "note": pa.array(["x"] * len(table))})
    check_columns(tmp_path / "s.parquet", SUMMARY, wide.schema)
    with pytest.raises(DamagedFileError, match=r"s.parquet: column 'trial' is double, a run's summary needs an integer$"):
        check_columns(tmp_path / "s.parquet", SUMMARY, wide.set_column(0, "trial", wide.column(0).cast(pa.float64())).schema)


def test_the_issue_case_through_the_console_script(tmp_path, good):
    """flexilc figures RUN with errors.parquet's e_q renamed: was AttributeError: 'DataFrame' object has no attribute 'e_q'."""
    run = shutil.copytree(good.run, tmp_path / "run")
    damage_parquet(run / "errors.parquet", "renamed", "e_q", None)
    res = subprocess.run(["flexilc", "figures", str(run)], capture_output=True, text=True, timeout=120)
    assert res.returncode == 2 and res.stdout == ""
    assert one_line(res.stderr) == (f"flexilc: error: no complete saved run at or below {run}; skipped 1: errors.parquet: "
                                    "column 'e_q' is missing, found 'e_q_rad' instead (a run's error history has trial, "
                                    "k, t, joint, e_q, e_dq, e_ddq, v, u, learner, scenario, seed)")

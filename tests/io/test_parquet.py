import numpy as np
import pandas as pd
import pyarrow.parquet as pq
import pytest

from flexilc.errors import ConfigError
from flexilc.io.parquet import first_trial_max_abs_e_q, read_errors, read_summary, write_history
from flexilc.run.driver import run_trials
from flexilc.run.history import SATURATION_TOL
from tests.helpers.experiments import setup_for
from tests.helpers.saturation import saturated_history


def test_parquet_round_trip(tmp_path):
    s = setup_for("learner=third_order", "scenario=initial_error")
    h = run_trials(s.loop, s.learner, s.scenario, 3, 0)
    write_history(tmp_path, h, s.keys)
    df = read_errors(tmp_path)
    assert len(df) == 3 * 3001 * 2
    assert list(df.columns[:7]) == ["trial", "k", "t", "joint", "e_q", "e_dq", "e_ddq"]
    row = df[(df.trial == 2) & (df.k == 1234) & (df.joint == 2)].iloc[0]
    assert row.e_q == h.errors[1, 0, 1234, 1] and row.e_ddq == h.errors[1, 2, 1234, 1]
    assert row.t == h.t[1234] and row.learner == "third_order" and row.scenario == "initial_error"
    wide = df.pivot_table(index=["trial", "k"], columns="joint", values="e_dq").to_numpy()
    np.testing.assert_array_equal(wide.reshape(3, 3001, 2), h.errors[:, 1])
    schema = pq.read_schema(tmp_path / "errors.parquet")
    assert str(schema.field("learner").type).startswith("dictionary")
    summary = read_summary(tmp_path)
    assert len(summary) == 6
    got = summary.sort_values(["trial", "joint"])["max_abs_e_q"].to_numpy().reshape(3, 2)
    np.testing.assert_array_equal(got, h.max_abs("e_q"))


def test_the_first_trials_error_per_joint_is_read_without_pandas(tmp_path):
    """A single run's closing account reads trial 1's max|e_q| back from summary.parquet; pandas (0.3–0.7 s to
    import) is not loaded for it, in a process that imports nothing else."""
    import subprocess
    import sys

    s = setup_for("learner=third_order", "scenario=initial_error")
    h = run_trials(s.loop, s.learner, s.scenario, 2, 0)
    write_history(tmp_path, h, s.keys)
    np.testing.assert_array_equal(first_trial_max_abs_e_q(tmp_path), h.max_abs("e_q")[0])
    code = ("import sys; from flexilc.io.parquet import first_trial_max_abs_e_q\n"
            f"print(first_trial_max_abs_e_q({str(tmp_path)!r}).tolist(), 'pandas' in sys.modules)")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == f"{h.max_abs('e_q')[0].tolist()} False", done.stdout


def test_pandas_filters_read_one_trial(tmp_path):
    s = setup_for("learner=first_order")
    h = run_trials(s.loop, s.learner, s.scenario, 2, 0)
    write_history(tmp_path, h, s.keys)
    one = pd.read_parquet(tmp_path / "errors.parquet", filters=[("trial", "==", 2), ("joint", "==", 1)])
    np.testing.assert_array_equal(one.e_q.to_numpy(), h.errors[1, 0, :, 0])


def test_output_levels_keep_the_trials_they_say(tmp_path):
    s = setup_for("learner=first_order")
    h = run_trials(s.loop, s.learner, s.scenario, 20, 0)  # past one row group of 16 trials
    write_history(tmp_path / "all", h, s.keys)
    full = read_summary(tmp_path / "all")
    assert write_history(tmp_path / "last", h, s.keys, histories="last") == ["errors.parquet", "summary.parquet"]
    last = read_errors(tmp_path / "last")
    assert set(last.trial) == {20}
    np.testing.assert_array_equal(last.e_q.to_numpy().reshape(3001, 2), h.errors[19, 0])
    assert write_history(tmp_path / "summary", h, s.keys, histories="summary") == ["summary.parquet"]
    assert not (tmp_path / "summary" / "errors.parquet").exists()
    for level in ("last", "summary"):  # the summary is the same whatever the level
        pd.testing.assert_frame_equal(read_summary(tmp_path / level), full, check_exact=True)
    with pytest.raises(ConfigError, match="output.histories must be one of all, last, summary, got 'some'"):
        write_history(tmp_path / "bad", h, s.keys, histories="some")


def test_the_commanded_torque_and_the_saturated_fraction_round_trip(tmp_path):
    """plant.u_max=[20] and inputs that drive the torque beyond it: errors.parquet's u is the commanded torque of
    every sample, summary.parquet's max_abs_u, u_max and sat_frac are its peak, the limit and the fraction of
    samples with |u| > 20 N·m (+ 1 µN·m), counted here from u itself."""
    s = setup_for("plant.u_max=[20]", "sim.T=1.0")
    h = saturated_history(s)
    write_history(tmp_path, h, s.keys)
    df = read_errors(tmp_path)
    u = df.pivot_table(index=["trial", "k"], columns="joint", values="u").to_numpy().reshape(3, -1, 2)
    np.testing.assert_array_equal(u, h.u)
    assert pq.read_schema(tmp_path / "errors.parquet").field("u").metadata == {b"unit": "N·m".encode()}
    summary = read_summary(tmp_path).sort_values(["trial", "joint"])
    frac = (np.abs(u) > 20.0 + SATURATION_TOL).mean(axis=1)
    assert frac[1:].min() > 0 and frac[0].max() == 0  # trial 1 (v = 0) stays within, the others do not
    np.testing.assert_array_equal(summary.sat_frac.to_numpy().reshape(3, 2), frac)
    np.testing.assert_array_equal(summary.max_abs_u.to_numpy().reshape(3, 2), np.abs(u).max(axis=1))
    assert set(summary.u_max) == {20.0} and np.abs(u).max() > 20.0


def test_runs_saved_before_the_torque_columns_still_read(tmp_path):
    """An errors.parquet without u and a summary.parquet without the torque columns (runs of older versions)
    pass the column check and read as they are; figures of such a run draw no torque figure."""
    from flexilc.experiment.saved import check_run
    from flexilc.plots.trials import render_all

    s = setup_for("learner=first_order", "sim.T=0.5", "trials=2")
    s.save(s.run(), tmp_path, rerun=False)
    for name, drop in (("errors.parquet", ["u"]), ("summary.parquet", ["max_abs_u", "u_max", "sat_frac"])):
        pq.write_table(pq.read_table(tmp_path / name).drop_columns(drop), tmp_path / name)
    run, why = check_run(tmp_path)
    assert why == "" and "u" not in run.errors and "sat_frac" not in run.summary
    files = render_all([run], {}, [1], tmp_path / "figures")
    assert files and not any(f.startswith("torque") for f in files)

"""`flexilc learn-step`: flexilc's own simulator plays the real arm, driven from outside through files."""

import sys

import numpy as np
import pandas as pd
import pytest

from flexilc.experiment.experiment import Experiment
from tests.helpers.cli import cli
from tests.helpers.measured_logs import issued_input

e2e = pytest.mark.e2e  # learn-step (and run, figures, view) through the entry point, a session of commands


def log_frame(t, q, v, dq=None, ddq=None):
    N, n = q.shape
    k, joint = np.meshgrid(np.arange(N), np.arange(1, n + 1), indexing="ij")
    cols = {"t": np.repeat(t, n), "joint": joint.ravel(), "q": q.ravel()}
    if dq is not None:
        cols["dq"] = dq.ravel()
    if ddq is not None:
        cols["ddq"] = ddq.ravel()
    cols["v"] = v.ravel()
    return pd.DataFrame(cols)


def play_arm(capsys, tmp_path, overrides, trials=10, noise=None, rates=True, suffix=".parquet"):
    """The arm: simulate each trial with the input learn-step wrote, log it, call learn-step."""
    exp = Experiment.from_overrides(*overrides)
    loop, n = exp.loop, exp.loop.n_joints
    x0 = loop.initial_state(exp.scenario.delta)
    rng = np.random.default_rng(7)
    state, v_file = tmp_path / "state", tmp_path / f"v{suffix}"
    code, err = cli(capsys, "learn-step", "--state", state, "--out", v_file, *overrides, "output.rerun=false")
    assert code == 0, err
    for k in range(1, trials + 1):
        v = issued_input(v_file, n)
        res = loop.simulate(x0, v)
        assert res.ok
        q, dq, ddq = res.x[:, :n], res.x[:, n:2 * n], res.ddq
        if noise is not None:
            q, dq, ddq = (s + sd * rng.standard_normal(s.shape) for s, sd in zip((q, dq, ddq), noise, strict=True))
        frame = log_frame(loop.grid.t, q, v, dq if rates else None, ddq if rates else None)
        data = tmp_path / f"trial_{k}{suffix}"
        frame.to_parquet(data) if suffix == ".parquet" else frame.to_csv(data, index=False, float_format="%.17g")
        code, err = cli(capsys, "learn-step", "--data", data, "--state", state, "--out", v_file, *overrides,
                        "output.rerun=false")
        assert code == 0, err
    return pd.read_parquet(state / "errors.parquet"), state


def flexilc_run(capsys, tmp_path, overrides, trials=10):
    out = tmp_path / "run"
    code, err = cli(capsys, "run", *overrides, f"trials={trials}", f"hydra.run.dir={out}", "output.rerun=false")
    assert code == 0, err
    return pd.read_parquet(out / "errors.parquet")


def max_e_q(errors):
    return errors.groupby("trial").e_q.apply(lambda s: s.abs().max()).to_numpy()


@pytest.mark.parametrize("overrides", [["learner=third_order", "scenario=initial_error"],
                                       ["learner=pd_q_first", "scenario=nominal"]])
@e2e
def test_round_trip_through_files_equals_flexilc_run_bit_for_bit(capsys, tmp_path, overrides):
    # 4 trials: from trial 4 on, the third-order law reads its three past trials from the state; bit-for-bit
    # equality does not depend on more
    suffix = ".parquet" if "pd_q_first" in overrides[0] else ".csv"
    measured, state = play_arm(capsys, tmp_path, overrides, trials=4, suffix=suffix)
    simulated = flexilc_run(capsys, tmp_path, overrides, trials=4)
    for col in ("trial", "k", "joint", "e_q", "e_dq", "e_ddq", "v"):
        assert np.array_equal(measured[col].to_numpy(), simulated[col].to_numpy()), col
    code, err = cli(capsys, "figures", state)
    assert code == 0, err


@e2e
def test_round_trip_with_measurement_noise_stays_within_its_effect(capsys, tmp_path):
    overrides = ["learner=pd_q_first", "scenario=disturbance"]
    noise = (1e-4, 1e-3, 1e-1)  # conf/scenario/disturbance.yaml
    measured, _ = play_arm(capsys, tmp_path, overrides, noise=noise)
    simulated = flexilc_run(capsys, tmp_path, overrides)
    a, b = max_e_q(measured), max_e_q(simulated)
    print("max|e_q| per trial, learn-step with noisy logs:", np.array2string(a, precision=4))
    print("max|e_q| per trial, flexilc run (its own noise):", np.array2string(b, precision=4))
    # learn-step sees (and stores) the noisy errors; the run stores the true ones
    assert np.all(np.abs(a - b) <= 0.1 * b + 5 * noise[0]), (a, b)
    assert a[-1] < 0.1 * a[0]


@e2e
def test_without_dq_and_ddq_in_the_log_the_learner_still_converges(capsys, tmp_path):
    overrides = ["learner=pd_q_first", "scenario=nominal"]
    measured, state = play_arm(capsys, tmp_path, overrides, rates=False)
    full = max_e_q(flexilc_run(capsys, tmp_path, overrides))
    derived = max_e_q(measured)
    print(f"max|e_q| at trial 10: {derived[-1]:.4g} rad with dq derived from q, {full[-1]:.4g} rad with measured dq")
    assert derived[-1] < 0.1 * derived[0] and derived[-1] < 2 * full[-1]
    info = pd.read_json(state / "run.json", typ="series")
    assert info["derived"] == ["dq", "ddq"]


def good_log():
    exp = Experiment.from_overrides("learner=first_order")
    loop = exp.loop
    res = loop.simulate(loop.initial_state(), np.zeros((loop.grid.n_samples, 2)))
    return loop.grid.t, res.x[:, :2], np.zeros((loop.grid.n_samples, 2))


def _bad_files(tmp_path):
    t, q, v = good_log()
    base = log_frame(t, q, v)
    cases = {}

    def put(name, frame, suffix=".parquet"):
        path = tmp_path / f"{name}{suffix}"
        frame.to_parquet(path) if suffix == ".parquet" else frame.to_csv(path, index=False)
        cases[name] = path

    put("wrong_period", log_frame(2 * t, q, v))
    put("gap", base.drop(index=[2000, 2001]))
    swapped = base.copy()
    swapped.loc[[10, 12], "t"] = swapped.loc[[12, 10], "t"].to_numpy()
    put("non_monotonic", swapped)
    nan = base.copy()
    nan.loc[5, "q"] = np.nan
    put("nan_sample", nan)
    put("missing_joint", base[base.joint == 1])
    put("units_column", base.rename(columns={"q": "q_deg"}))
    (tmp_path / "empty.csv").write_text("")
    cases["empty"] = tmp_path / "empty.csv"
    put("foreign", pd.DataFrame({"a": [1, 2], "b": [3.0, 4.0]}))
    put("missing_v", base.drop(columns="v"))
    put("short_horizon", base[base.t < 1.0])
    put("degrees", base.assign(q=np.degrees(base.q)))
    put("extra_joint", pd.concat([base, base[base.joint == 2].assign(joint=3)]))
    put("late_start", base.assign(t=base.t + 0.5))
    put("header_only", base.iloc[:0], suffix=".csv")
    text = base.astype({"q": object})
    text.loc[7, "q"] = "n/a"
    put("text_in_q", text, suffix=".csv")
    (tmp_path / "corrupt.parquet").write_bytes(b"PAR1 this is not parquet")
    cases["corrupt"] = tmp_path / "corrupt.parquet"
    (tmp_path / "log.txt").write_text("t,joint,q,v\n")
    cases["unknown_suffix"] = tmp_path / "log.txt"
    cases["no_such_file"] = tmp_path / "nope.parquet"
    return cases


EXPECTED = {"wrong_period": "sampling period", "gap": "gap", "non_monotonic": "does not increase",
            "nan_sample": "column 'q', row 5", "missing_joint": "joint 2 has no samples", "units_column": "q_deg",
            "empty": "empty", "foreign": "column 't' is missing", "missing_v": "column 'v' is missing",
            "short_horizon": "samples per joint", "degrees": "degrees", "extra_joint": "joint 3",
            "late_start": "starts at t = 0", "header_only": "no rows", "text_in_q": "column 'q', row 7",
            "corrupt": "not a readable parquet", "unknown_suffix": "unknown format", "no_such_file": "no such file"}


@e2e
def test_bad_measured_files_give_exit_2_and_one_line(capsys, tmp_path):
    cases = _bad_files(tmp_path)
    assert len(cases) == len(EXPECTED) >= 10
    for name, path in cases.items():
        code, err = cli(capsys, "learn-step", "--new", "--data", path, "--state", tmp_path / f"st_{name}",
                        "--out", tmp_path / "v.parquet", "learner=first_order")
        lines = err.strip().splitlines()
        assert code == 2 and len(lines) == 1, (name, code, err)
        assert EXPECTED[name] in lines[0] and str(path.name) in lines[0] and "Traceback" not in err, (name, lines[0])


@e2e
def test_a_log_at_another_rate_is_resampled_when_asked(capsys, tmp_path):
    t, q, v = good_log()
    coarse = log_frame(t[::2], q[::2], v[::2])
    path = tmp_path / "coarse.parquet"
    coarse.to_parquet(path)
    args = ["learn-step", "--new", "--data", path, "--out", tmp_path / "v.parquet", "learner=first_order",
            "output.rerun=false"]
    code, err = cli(capsys, *args, "--state", tmp_path / "a")
    assert code == 2 and "measured.resample=true" in err
    code, err = cli(capsys, *args, "--state", tmp_path / "b", "measured.resample=true")
    assert code == 0, err
    v_2 = issued_input(tmp_path / "v.parquet", 2)
    assert len(v_2) == len(t) and np.abs(v_2).max() > 0
    # the next log at 2 ms holds every other sample of v_2: checked at its own times, it is the issued input
    log_frame(t[::2], q[::2], v_2[::2]).to_parquet(path)
    args = [a for a in args if a != "--new"]
    code, err = cli(capsys, *args, "--state", tmp_path / "b", "measured.resample=true")
    assert code == 0, err


@e2e
def test_a_state_is_refused_by_another_learner(capsys, tmp_path):
    t, q, v = good_log()
    path = tmp_path / "trial.parquet"
    log_frame(t, q, v).to_parquet(path)
    common = ["learn-step", "--data", path, "--state", tmp_path / "st", "--out", tmp_path / "v.parquet"]
    assert cli(capsys, *common, "--new", "learner=first_order")[0] == 0
    assert (tmp_path / "st" / "run.json").exists() and (tmp_path / "st" / "errors.parquet").exists()
    code, err = cli(capsys, *common, "learner=third_order")
    assert code == 2 and "learner = 'first_order'" in err


SAFE = ["learner=pd_q_first", "sim.T=1.0", "output.rerun=false"]


def _session_at_trial_2(capsys, tmp_path):
    """A session that measured trial 1 and issued v_2; the log of trial 1 and v_2 (shape (N, n))."""
    exp = Experiment.from_overrides(*SAFE)
    loop = exp.loop
    state, out = tmp_path / "state", tmp_path / "v.parquet"
    code, err = cli(capsys, "learn-step", "--state", state, "--out", out, *SAFE)
    assert code == 0, err
    res = loop.simulate(loop.initial_state(), np.zeros((loop.grid.n_samples, 2)))
    log_1 = tmp_path / "trial_1.parquet"
    log_frame(loop.grid.t, res.x[:, :2], np.zeros((loop.grid.n_samples, 2))).to_parquet(log_1)
    code, err = cli(capsys, "learn-step", "--data", log_1, "--state", state, "--out", out, *SAFE)
    assert code == 0, err
    return loop, state, out, log_1, issued_input(out, 2)


@e2e
def test_the_first_call_makes_the_state_and_says_so(capsys, tmp_path):
    from flexilc.cli.app import main

    state, out = tmp_path / "new" / "state", tmp_path / "v.parquet"
    argv, sys.argv = sys.argv, ["flexilc", "learn-step", "--state", str(state), "--out", str(out), *SAFE]
    try:
        with pytest.raises(SystemExit) as exited:  # typer's standalone mode exits 0
            main()
    finally:
        sys.argv = argv
    said = capsys.readouterr().out
    assert exited.value.code in (0, None)
    assert f"new state {state} (made)" in said and f"record {tmp_path / 'v.json'}" in said, said
    assert (state / "session.json").is_file() and (state / "next_input.npz").is_file()
    with np.load(state / "next_input.npz") as issued:
        assert int(issued["trial"]) == 1 and not issued["v"].any()
    record = pd.read_json(tmp_path / "v.json", typ="series")  # the side file: --out's name with .json
    assert record["next_trial"] == 1 and record["created"]


@e2e
def test_data_on_a_state_that_does_not_exist_is_refused_without_new(capsys, tmp_path):
    t, q, v = good_log()
    log = tmp_path / "trial.parquet"
    log_frame(t, q, v).to_parquet(log)
    args = ["learn-step", "--data", log, "--state", tmp_path / "misspelt", "--out", tmp_path / "v.parquet",
            "learner=first_order", "output.rerun=false"]
    code, err = cli(capsys, *args)
    assert code == 2 and "does not exist" in err and "--new" in err and len(err.strip().splitlines()) == 1, err
    assert not (tmp_path / "misspelt").exists() and not (tmp_path / "v.parquet").exists()
    code, err = cli(capsys, *args, "--new")
    assert code == 0, err
    assert (tmp_path / "misspelt" / "measured" / "trial_00001.npz").is_file()
    code, err = cli(capsys, *args, "--new")  # --new on a session that exists: refused, the session kept
    assert code == 2 and "already holds a session (1 trials" in err, err


def _recorded_trials(rrd):
    """The trial numbers whose e_q of joint 1 the recording holds."""
    from rerun.chunk import RrdReader

    return sorted({int(str(c.entity_path).rsplit("/", 1)[1]) for c in RrdReader(rrd).stream()
                   if str(c.entity_path).startswith("/trials/e_q/joint_1/")})


@e2e
def test_a_step_writes_no_recording_and_view_makes_it_from_the_measured_trials(capsys, tmp_path):
    """A step leaves run.rrd alone (no Rerun import, no rewrite of every trial); `flexilc view STATE` makes it
    from the measured trials, keeps it while the state does not change, and makes it again after a step."""
    from flexilc.cli.view import recordings

    loop, state, out, _, v_2 = _session_at_trial_2(capsys, tmp_path)
    assert not (state / "run.rrd").exists()
    rrd = recordings([state])[0]
    assert rrd == state / "run.rrd" and _recorded_trials(rrd) == [1]
    made = rrd.stat().st_mtime_ns
    assert recordings([state]) == [rrd] and rrd.stat().st_mtime_ns == made, "an up-to-date recording is kept"
    res = loop.simulate(loop.initial_state(), v_2)
    log_2 = tmp_path / "trial_2.parquet"
    log_frame(loop.grid.t, res.x[:, :2], v_2).to_parquet(log_2)
    code, err = cli(capsys, "learn-step", "--data", log_2, "--state", state, "--out", out, *SAFE)
    assert code == 0, err
    assert rrd.stat().st_mtime_ns == made, "the step did not touch the recording"
    assert _recorded_trials(recordings([state])[0]) == [1, 2]
    errors = pd.read_parquet(state / "errors.parquet")
    assert sorted(errors.trial.unique()) == [1, 2], "errors.parquet holds every measured trial after each step"


@pytest.mark.e2e
def test_a_step_does_not_import_rerun_or_matplotlib(capsys, tmp_path):
    """In a fresh process, as a lab's script calls it: a step with a log needs neither the recording's
    library nor the figures'."""
    import subprocess

    _, state, out, log_1, v_2 = _session_at_trial_2(capsys, tmp_path)
    exp = Experiment.from_overrides(*SAFE)
    res = exp.loop.simulate(exp.loop.initial_state(), v_2)
    log_2 = tmp_path / "trial_2.parquet"
    log_frame(exp.loop.grid.t, res.x[:, :2], v_2).to_parquet(log_2)
    argv = ["flexilc", "learn-step", "--data", str(log_2), "--state", str(state), "--out", str(out), *SAFE]
    code = (f"import sys; from flexilc.cli.app import main; sys.argv = {argv!r}\n"
            "try:\n    main()\nexcept SystemExit as e:\n    assert e.code in (0, None), e.code\n"
            "print(sorted(m for m in ('rerun', 'matplotlib') if m in sys.modules))")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert "trial 2 measured" in done.stdout and done.stdout.strip().endswith("[]"), done.stdout


@e2e
def test_a_step_with_the_same_overrides_reuses_the_states_config_and_other_overrides_compose(capsys, tmp_path,
                                                                                           monkeypatch):
    import flexilc.config.compose as compose

    loop, state, out, _, v_2 = _session_at_trial_2(capsys, tmp_path)
    assert (state / ".hydra" / "overrides.yaml").is_file()
    res = loop.simulate(loop.initial_state(), v_2)
    log_2 = tmp_path / "trial_2.parquet"
    log_frame(loop.grid.t, res.x[:, :2], v_2).to_parquet(log_2)
    composed = []
    real = compose.compose_config
    monkeypatch.setattr(compose, "compose_config", lambda overrides: composed.append(overrides) or real(overrides))
    tol = ["measured.v_tol=1e-5"]
    code, err = cli(capsys, "learn-step", "--data", log_2, "--state", state, "--out", out, *SAFE, *tol)
    assert code == 0 and composed == [[*SAFE, *tol]], (err, composed)  # new overrides: composed
    with np.load(state / "next_input.npz") as issued:
        v_3 = issued["v"]
    res = loop.simulate(loop.initial_state(), v_3)
    log_3 = tmp_path / "trial_3.parquet"
    log_frame(loop.grid.t, res.x[:, :2], v_3).to_parquet(log_3)
    code, err = cli(capsys, "learn-step", "--data", log_3, "--state", state, "--out", out, *SAFE, *tol)
    assert code == 0 and len(composed) == 1, (err, composed)  # the same again: the state's config, not composed
    assert sorted(pd.read_parquet(state / "errors.parquet").trial.unique()) == [1, 2, 3]


@e2e
def test_view_of_a_state_without_a_measured_trial_says_so(capsys, tmp_path):
    state, out = tmp_path / "state", tmp_path / "v.parquet"
    assert cli(capsys, "learn-step", "--state", state, "--out", out, *SAFE)[0] == 0
    code, err = cli(capsys, "view", state)
    assert code == 2 and "no measured trial yet" in err and len(err.strip().splitlines()) == 1, err


@e2e
def test_the_same_log_twice_is_refused(capsys, tmp_path):
    _, state, out, log_1, _ = _session_at_trial_2(capsys, tmp_path)
    code, err = cli(capsys, "learn-step", "--data", log_1, "--state", state, "--out", out, *SAFE)
    assert code == 2 and len(err.strip().splitlines()) == 1, err
    assert "v differs from the input issued for trial 2" in err and "the log of trial 1 again?" in err, err
    with np.load(state / "next_input.npz") as issued:
        assert int(issued["trial"]) == 2, "a refused log leaves the state as it was"


@e2e
def test_a_log_whose_v_is_not_the_issued_input_is_refused_and_one_within_v_tol_is_accepted(capsys, tmp_path):
    loop, state, out, _, v_2 = _session_at_trial_2(capsys, tmp_path)
    t = loop.grid.t
    res = loop.simulate(loop.initial_state(), v_2)
    other = v_2.copy()
    other[600, 1] += 0.01  # one sample of joint 2, 0.01 N·m off
    log = tmp_path / "trial_2.parquet"
    log_frame(t, res.x[:, :2], other).to_parquet(log)
    code, err = cli(capsys, "learn-step", "--data", log, "--state", state, "--out", out, *SAFE)
    assert code == 2 and "by 0.01 N·m at t = 0.6 s, joint 2" in err and "is it the log of trial 2?" in err, err
    log_frame(t, res.x[:, :2], v_2.astype(np.float32).astype(float)).to_parquet(log)  # v logged in float32: 7 digits
    code, err = cli(capsys, "learn-step", "--data", log, "--state", state, "--out", out, *SAFE)
    assert code == 0, err


def test_joint_names_default_to_the_plants_and_are_checked():
    from flexilc.apps.learn_step import joint_names
    from flexilc.errors import ConfigError

    paper = Experiment.from_overrides("learner=first_order")
    assert joint_names(paper, {"joints": None}) == ["joint1", "joint2"]
    assert joint_names(paper, {"joints": ["shoulder", "elbow"]}) == ["shoulder", "elbow"]
    for bad in (["a"], ["a", "a"]):
        with pytest.raises(ConfigError, match="2 distinct names"):
            joint_names(paper, {"joints": bad})
    ur5 = Experiment.from_overrides("experiment=urdf_ur5")
    assert joint_names(ur5, {"joints": None}) == ["shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint",
                                                   "wrist_1_joint", "wrist_2_joint", "wrist_3_joint"]


@e2e
def test_a_directory_that_is_not_a_session_is_refused_and_an_older_state_says_so(capsys, tmp_path):
    (tmp_path / "other").mkdir()
    (tmp_path / "other" / "notes.txt").write_text("mine")
    (tmp_path / "old" / "measured").mkdir(parents=True)  # a state of learn-step before session.json
    for name, extra in (("other", ""), ("old", "made by an older flexilc")):
        code, err = cli(capsys, "learn-step", "--state", tmp_path / name, "--out", tmp_path / "v.parquet",
                        "learner=first_order")
        assert code == 2 and "not a learn-step state (no session.json)" in err and extra in err, err
    assert (tmp_path / "other" / "notes.txt").read_text() == "mine" and not (tmp_path / "v.parquet").exists()


@e2e
def test_under_torque_limits_the_next_input_is_clipped_to_the_logged_feedback_torque(capsys, tmp_path):
    """The driver's rule on a real arm: with plant.u_max, pd_q_first's v_2 is clipped so that the commanded torque
    predicted from the log, (u_1 − v_1) + v_2, stays within ±u_max; a log without u says it cannot clip."""
    limited = ["learner=pd_q_first", "plant.u_max=[12]", "trials=2", "output.rerun=false"]
    loop = Experiment.from_overrides(*limited).loop
    res = loop.simulate(loop.initial_state(), np.zeros((loop.grid.n_samples, 2)))
    for with_u in (True, False):
        state, out = tmp_path / f"state_{with_u}", tmp_path / f"v_{with_u}.parquet"
        assert cli(capsys, "learn-step", "--state", state, "--out", out, *limited)[0] == 0
        frame = log_frame(loop.grid.t, res.x[:, :2], np.zeros((loop.grid.n_samples, 2)), res.x[:, 2:4], res.ddq)
        if with_u:
            frame["u"] = res.u.ravel()
        frame.to_parquet(log := tmp_path / f"trial_1_{with_u}.parquet")
        code, err = cli(capsys, "learn-step", "--data", log, "--state", state, "--out", out, *limited)
        assert code == 0, err
        v_2 = issued_input(out, 2)
        record = pd.read_json(out.with_suffix(".json"), typ="series")["limits"]
        if with_u:
            assert np.abs(res.u + v_2).max() <= 12.0 + 1e-9 and record["clipped"] > 0 and err == ""
        else:
            assert np.abs(res.u + v_2).max() > 12.0 and record["clipped"] is None
            assert err.strip() == "flexilc: warning: the log has no commanded torque u: the next input is not clipped"

"""ROS 2 bags: a simulated trial recorded with rosbags' own writer reads like its Parquet log; bad bags exit 2."""

import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from omegaconf import OmegaConf
from rosbags.rosbag2 import Reader, StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

from flexilc.apps.learn_step import learn_step
from flexilc.experiment.experiment import Experiment
from flexilc.io.rosbag import read_bag
from tests.apps.test_learn_step import log_frame
from tests.helpers.cli import cli
from tests.helpers.measured_logs import issued_input

STORE = get_typestore(Stores.ROS2_HUMBLE)
JS, HEADER, TIME = (STORE.types[t] for t in ("sensor_msgs/msg/JointState", "std_msgs/msg/Header",
                                              "builtin_interfaces/msg/Time"))
OVERRIDES = ["learner=pd_q_first", "sim.T=1.0", "output.rerun=false"]
JITTER = 50e-6  # s, the stamps' jitter: ±50 µs at 1 kHz (measured.jitter = 0.1 allows ±100 µs)
NAMES = ["joint2", "joint1"]  # the bag names the joints in another order than the config (joint1, joint2)
START_NS = 1_765_000_000_123_456_789  # a wall-clock start: stamps are absolute in a real bag
README = Path(__file__).resolve().parents[2] / "README.md"


def joint_state(ns, names, position=(), velocity=(), effort=()):
    stamp = TIME(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)
    return JS(header=HEADER(stamp=stamp, frame_id=""), name=list(names), position=np.asarray(position, float),
              velocity=np.asarray(velocity, float), effort=np.asarray(effort, float))


def write_bag(path, stamps_ns, states, inputs, storage=StoragePlugin.MCAP, states_type=None, states_ns=None):
    """A rosbag2 at ``path``, written with rosbags' own writer: ``states`` and ``inputs`` are lists of
    :func:`joint_state` keyword dicts (None: no such topic), stamped ``stamps_ns`` (the states ``states_ns``
    if given); ``states_type`` writes the states' positions as another message type."""
    with Writer(path, version=8, storage_plugin=storage) as writer:
        for topic, msgs, times in (("/joint_states", states, stamps_ns if states_ns is None else states_ns),
                                   ("/flexilc/v", inputs, stamps_ns)):
            if msgs is None:
                continue
            msgtype = states_type if topic == "/joint_states" and states_type else JS.__msgtype__
            conn = writer.add_connection(topic, msgtype, typestore=STORE)
            for ns, kw in zip(times, msgs, strict=True):
                msg = (joint_state(int(ns), **kw) if msgtype == JS.__msgtype__ else STORE.types[msgtype](
                    layout=STORE.types["std_msgs/msg/MultiArrayLayout"](dim=[], data_offset=0), data=kw["position"]))
                writer.write(conn, int(ns), STORE.serialize_cdr(msg, msgtype))


@pytest.fixture(scope="module")
def trial(tmp_path_factory):
    """Trial 2 of a learn-step session on the simulator (trial 1 with v = 0, v_2 from learn-step), the
    state before it, and its signals at the grid times and at jittered stamps."""
    tmp = tmp_path_factory.mktemp("session")
    exp = Experiment.from_overrides(*OVERRIDES)
    loop, n = exp.loop, exp.loop.n_joints
    grid, x0 = loop.grid, loop.initial_state(exp.scenario.delta)
    state, v_file = tmp / "state", tmp / "v.parquet"
    measured = OmegaConf.to_container(exp.config.measured)
    learn_step(exp, state, None, v_file, measured)
    res = loop.simulate(x0, np.zeros((grid.n_samples, n)))
    log_frame(grid.t, res.x[:, :n], np.zeros((grid.n_samples, n)), res.x[:, n:2 * n]).to_parquet(tmp / "trial_1.parquet")
    learn_step(exp, state, tmp / "trial_1.parquet", v_file, measured)
    v = issued_input(v_file, n)
    res = loop.simulate(x0, v)
    assert res.ok and np.abs(v).max() > 0.1
    q, dq, ddq, u = res.x[:, :n], res.x[:, n:2 * n], res.ddq, res.u
    jerk = np.gradient(ddq, grid.dt, axis=0)
    rng = np.random.default_rng(3)
    delta = rng.uniform(-JITTER, JITTER, grid.n_samples)
    delta[0] = 0.0  # t = 0 is the first stamp
    d = delta[:, None]
    at_stamp = {"q": q + dq * d + ddq * d ** 2 / 2, "dq": dq + ddq * d + jerk * d ** 2 / 2,
                "u": u + np.gradient(u, grid.dt, axis=0) * d}  # each signal at its sample's true time t_k + δ_k
    stamps = START_NS + np.rint((grid.t + delta) * 1e9).astype(np.int64)
    return {"exp": exp, "grid": grid, "state": state, "q": q, "dq": dq, "ddq": ddq, "u": u, "v": v, "jerk": jerk,
            "at_stamp": at_stamp, "stamps": stamps, "tmp": tmp}


def messages(tr, order=NAMES):
    """The JointState keyword dicts of both topics, joints in ``order`` (the config's joints are joint1, joint2)."""
    col = [int(name[-1]) - 1 for name in order]
    s = tr["at_stamp"]
    states = [{"names": order, "position": s["q"][k, col], "velocity": s["dq"][k, col], "effort": s["u"][k, col]}
              for k in range(tr["grid"].n_samples)]
    inputs = [{"names": order, "effort": tr["v"][k, col]} for k in range(tr["grid"].n_samples)]
    return states, inputs


def interpolation_bound(tr):
    """How far linear interpolation between stamps jittered by ±J may put a signal s off its grid values:
    a grid time lies between two stamps at most J and dt + J away, so |error| ≤ ½·J·(dt + J)·max|s''|
    (s'' = ddq for q, the jerk for dq; their maxima between samples taken as 10 % above those at the
    samples), plus J·|s'| at the last sample, where np.interp holds the last stamp's value if that stamp
    comes before T."""
    J, dt = JITTER, tr["grid"].dt
    inner = {s: 1.1 * 0.5 * J * (dt + J) * np.abs(tr[d2]).max() for s, d2 in (("q", "ddq"), ("dq", "jerk"))}
    last = {"q": J * np.abs(tr["dq"][-1]).max(), "dq": J * np.abs(tr["ddq"][-1]).max()}
    return inner, last


@pytest.mark.parametrize("storage", [StoragePlugin.MCAP, StoragePlugin.SQLITE3], ids=["mcap", "sqlite3"])
def test_a_jittered_bag_reads_as_the_grid_signals_within_the_interpolation_bound(tmp_path, trial, storage):
    bag = tmp_path / "bag"
    write_bag(bag, trial["stamps"], *messages(trial), storage=storage)
    suffix = {StoragePlugin.MCAP: ".mcap", StoragePlugin.SQLITE3: ".db3"}[storage]
    assert [p.suffix for p in bag.iterdir() if p.name != "metadata.yaml"] == [suffix]
    cfg = trial["exp"].config.measured
    measured = {"topics": dict(cfg.topics), "derive": dict(cfg.derive), "resample": False, "jitter": cfg.jitter}
    got = read_bag(bag, trial["grid"], ["joint1", "joint2"], 20.0, measured)
    inner, last = interpolation_bound(trial)
    for name in ("q", "dq"):
        err = np.abs(getattr(got, name) - trial[name])
        print(f"{storage.name} {name}: max error {err[:-1].max():.3g} (bound {inner[name]:.3g}), "
              f"last sample {err[-1].max():.3g} (bound {inner[name] + last[name]:.3g})")
        assert err[:-1].max() <= inner[name] and err[-1].max() <= inner[name] + last[name], name
        assert err.max() > 0, "the jitter was interpolated away, not ignored"
    np.testing.assert_array_equal(got.v, trial["v"])  # v: the sample applied at each tick, as issued (held, exact)
    assert got.derived == ("ddq",)  # JointState carries no acceleration


@pytest.mark.e2e
@pytest.mark.parametrize("storage", [StoragePlugin.MCAP, StoragePlugin.SQLITE3], ids=["mcap", "sqlite3"])
def test_learn_step_on_a_bag_gives_the_next_input_of_the_parquet_log(capsys, tmp_path, trial, storage):
    bag, log = tmp_path / "trial_2", tmp_path / "trial_2.parquet"
    write_bag(bag, trial["stamps"], *messages(trial), storage=storage)
    grid = trial["grid"]
    log_frame(grid.t, trial["q"], trial["v"], trial["dq"]).to_parquet(log)  # the exact grid samples, dq but no ddq
    outs = {}
    for name, data in (("parquet", log), ("bag", bag)):
        state = tmp_path / f"state_{name}"
        shutil.copytree(trial["state"], state)
        outs[name] = tmp_path / f"v_{name}.parquet"
        code, err = cli(capsys, "learn-step", "--data", data, "--state", state, "--out", outs[name],
                        "--out-bag", tmp_path / f"v_{name}_bag", *OVERRIDES)
        assert code == 0, err
    va, vb = (pd.read_parquet(outs[k]).v.to_numpy() for k in ("parquet", "bag"))
    with Reader(tmp_path / "v_bag_bag") as reader:  # the next input as a bag holds the same numbers
        np.testing.assert_array_equal(
            np.concatenate([STORE.deserialize_cdr(raw, c.msgtype).effort for c, _, raw in reader.messages()]), vb)
    inner, last = interpolation_bound(trial)
    # pd_q_first: v_3 = Q(v_2 + B·(e_q + 0.5 s·e_dq) led by 0.15 s), B = 40 N·m/rad; Q a zero-phase
    # Butterworth whose impulse response sums to 1 in absolute value within a few %: allow 1.2
    bound = 1.2 * 40 * (inner["q"] + last["q"] + 0.5 * (inner["dq"] + last["dq"]))
    print(f"{storage.name}: max|v_3(bag) - v_3(parquet)| = {np.abs(va - vb).max():.3g} N·m (bound {bound:.3g}), "
          f"max|v_3| = {np.abs(va).max():.3g} N·m")
    assert 0 < np.abs(va - vb).max() <= bound


@pytest.mark.e2e  # flexilc learn-step through its entry point
def test_learn_step_writes_its_next_input_as_a_bag_that_reads_back(capsys, tmp_path):
    out_bag, out = tmp_path / "v_bag", tmp_path / "v.parquet"
    args = ["learn-step", "--state", tmp_path / "st", "--out", out, "--out-bag", out_bag, *OVERRIDES]
    code, err = cli(capsys, *args, "measured.joints=[shoulder,elbow]")
    assert code == 0, err
    with Reader(out_bag) as reader:
        assert reader.topics["/flexilc/v"].msgtype == "sensor_msgs/msg/JointState"
        msgs = [STORE.deserialize_cdr(raw, c.msgtype) for c, _, raw in reader.messages()]
    frame = pd.read_parquet(out)
    assert len(msgs) == frame.k.nunique() and all(list(m.name) == ["shoulder", "elbow"] for m in msgs)
    assert msgs[7].header.stamp.sec == 0 and msgs[7].header.stamp.nanosec == 7_000_000
    np.testing.assert_array_equal(np.stack([m.effort for m in msgs]).ravel(), frame.v.to_numpy())
    (tmp_path / "not_a_bag").mkdir()
    (tmp_path / "not_a_bag" / "keep.txt").write_text("mine")
    code, err = cli(capsys, "learn-step", "--state", tmp_path / "st2", "--out", out, "--out-bag", tmp_path / "not_a_bag",
                    *OVERRIDES)
    assert code == 2 and "not a rosbag2 directory" in err and (tmp_path / "not_a_bag" / "keep.txt").exists()


def _bad_bags(tmp_path, tr):
    """The four bad bags, each with the words its error line must hold."""
    states, inputs = messages(tr)
    stamps = tr["stamps"]
    lacking = [dict(m, names=["joint1", "joint3"]) if k >= 400 else m for k, m in enumerate(states)]
    keep = np.r_[0:500, 519:len(stamps)]  # 19 messages lost: one step of 20 ms, to t ≈ 0.519 s

    def at(k):  # how the error line names message k's time: its stamp, s from the first
        return f"{(stamps[k] - stamps[0]) * 1e-9:.6f} s"
    cases = {"missing_topic": (dict(states=states, inputs=None), "topic /flexilc/v is not in the bag"),
             "wrong_type": (dict(states=states, inputs=inputs, states_type="std_msgs/msg/Float64MultiArray"),
                            "topic /joint_states is std_msgs/msg/Float64MultiArray"),
             "joint_absent": (dict(states=lacking, inputs=inputs), f"topic /joint_states, t = {at(400)}"),
             "gap": (dict(states=[states[i] for i in keep], inputs=inputs, states_ns=stamps[keep]),
                     f"topic /joint_states, t = {at(519)}")}
    for name, (kw, _) in cases.items():
        write_bag(tmp_path / name, stamps, **kw)
    return {name: (tmp_path / name, expect) for name, (_, expect) in cases.items()}


EXTRA = {"joint_absent": "joint 'joint2' is not in the message", "gap": "a gap or uneven step (0.02"}


@pytest.mark.e2e
def test_bad_bags_give_exit_2_and_one_line_naming_topic_joint_or_time(capsys, tmp_path, trial):
    bags = _bad_bags(tmp_path, trial)
    assert len(bags) == 4
    for name, (path, expect) in bags.items():
        code, err = cli(capsys, "learn-step", "--new", "--data", path, "--state", tmp_path / f"st_{name}",
                        "--out", tmp_path / "v.parquet", *OVERRIDES)
        lines = err.strip().splitlines()
        print(name, "->", lines[-1] if lines else "")
        assert code == 2 and len(lines) == 1 and "Traceback" not in err, (name, err)
        assert expect in lines[0] and EXTRA.get(name, "") in lines[0] and str(path) in lines[0], (name, lines[0])
        assert not (tmp_path / f"st_{name}").exists(), "a refused log makes no state"


@pytest.mark.e2e  # the README's session: learn-step in child processes
def test_the_readme_ros_session_runs_as_written(capfd, tmp_path, monkeypatch):
    text = README.read_text()
    section = text[text.index("## ROS 2 logs"):]
    start = section.index("```python\n") + len("```python\n")
    code = section[start:section.index("```", start)]
    monkeypatch.chdir(tmp_path)
    exec(compile(code, "README.md", "exec"), {"__name__": "readme"})  # noqa: S102 - the README's own example
    said = capfd.readouterr().out
    quoted = section[section.index("It prints `") + len("It prints `"):].split("`")[0]
    assert quoted in said and "trial 3 measured, max|e_q| = [0.04117" in said, said
    with np.load(tmp_path / "state" / "next_input.npz") as issued:
        assert int(issued["trial"]) == 4

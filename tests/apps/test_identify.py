"""`flexilc identify`: the plant's parameters from measured trials made with flexilc's simulator as the arm."""

import numpy as np
import pytest

from flexilc.apps.identify import check_identifiable, check_preset, identify, identify_logs, parameters, with_values
from flexilc.errors import ConfigError
from flexilc.experiment.experiment import Experiment
from flexilc.io.measured import read_log
from flexilc.plant.planar import planar_chain
from tests.helpers.cli import cli
from tests.helpers.measured_logs import simulate_logs, true_loop, write_log

SHORT = ("sim.T=1.0", "identify.params=[K,J]")  # the paper's move, its first second
TRUE = {"K": (700.0, 760.0), "J": (6.5, 6.0)}
TRUTH = np.array([*TRUE["K"], *TRUE["J"]])


@pytest.fixture(scope="module")
def short():
    return Experiment.from_overrides(*SHORT)


def read(exp, paths):
    measured = dict(exp.config.measured)
    return [read_log(p, exp.nominal.grid, 2, exp.nominal.q_bound, measured, None) for p in paths]


def test_noiseless_trial_gives_the_true_parameters(short, tmp_path):
    """From the nominal model (K = 1000, J = 5), one noiseless trial of the true arm (K and J 24-30 % off,
    a start offset of 2 mrad) gives K and J to 1e-6 and the offsets to 1e-9 rad; the residual is ~0."""
    paths = simulate_logs(true_loop(short, **TRUE), tmp_path, 1, delta=(0.002, -0.001))
    est = identify(short.nominal, read(short, paths), ["K", "J"], {"q": 1e-3})
    assert [p.name for p in est.params] == ["K_1", "K_2", "J_1", "J_2"]
    np.testing.assert_allclose(est.theta, TRUTH, rtol=1e-6)
    np.testing.assert_allclose(est.offsets, [[0.002, -0.001]], atol=1e-9)
    assert est.rms["q"] < 1e-9 and est.condition < 1e3


def test_standard_errors_cover_the_truth_with_noise(short, tmp_path):
    """Two trials with σ_q = 1e-3 rad: each estimate lies within 2.5 of its standard errors of the truth,
    the standard errors are small (below 2 % of the value) and the fit's RMS residual is the noise's."""
    paths = simulate_logs(true_loop(short, **TRUE), tmp_path, 2, sigma_q=1e-3, seed=3)
    est = identify(short.nominal, read(short, paths), ["K", "J"], {"q": 1e-3})
    assert np.all(np.abs(est.theta - TRUTH) <= 2.5 * est.se), (est.theta, est.se)
    assert np.all(est.se < 0.02 * TRUTH)
    assert est.rms["q"] == pytest.approx(1e-3, rel=0.05)


def test_preset_round_trip(short, tmp_path):
    """The preset written to <dir>/plant/est.yaml composes, with hydra.searchpath, to a plant whose K and J
    are the estimates and whose other keys are the configured plant's."""
    paths = simulate_logs(true_loop(short, **TRUE), tmp_path, 1, sigma_q=1e-4, seed=1)
    out = tmp_path / "conf" / "plant" / "est.yaml"
    est, written = identify_logs(short, paths, out)
    assert written == out and "± " in out.read_text() and "hydra.searchpath" in out.read_text()
    plant = Experiment.from_overrides(*SHORT, f"hydra.searchpath=[file://{tmp_path / 'conf'}]", "plant=est").nominal.plant
    assert plant == est.plant
    assert plant.K == tuple(est.theta[:2]) and plant.J == tuple(est.theta[2:])


def test_chain_masses_scale_their_inertia():
    """A chain's body mass is estimated with its inertia scaled along (a heavier body of the same shape); a
    planar chain's preset holds it, a URDF's is refused before the fit."""
    plant = planar_chain(3, m=[1.0, 0.8, 0.4], L=[0.6, 0.5, 0.3], I=0.01)
    params = parameters(plant, ["m2", "K_3"])
    assert [p.name for p in params] == ["m_2", "K_3"]
    heavier = with_values(plant, params, np.array([2 * plant.mass[1], 500.0]))
    assert heavier.mass[1] == 2 * plant.mass[1] and heavier.inertia[1, 2, 2] == pytest.approx(2 * plant.inertia[1, 2, 2])
    assert heavier.K[2] == 500.0 and heavier.inertia[0, 2, 2] == plant.inertia[0, 2, 2]
    assert "I" in check_preset({"model": "planar_chain"}, params)  # the preset writes m and I
    with pytest.raises(ConfigError, match=r"plant.model=urdf has no key 'm' for m_2 .*drop m_2"):
        check_preset({"model": "urdf", "robot": "ur5"}, params)  # a URDF's masses are its file's


@pytest.mark.e2e  # flexilc identify through its entry point
def test_refusals_are_one_line(capsys, tmp_path, short):
    """Exit 2 with one line: a trial at rest (nothing identifiable), a parameter the plant does not have, a signal
    the log does not measure, a log at another period, a log with NaN, a log shorter than the horizon."""
    held = ("reference=septic", "reference.q_final=[-1.57,2.967]", "feedback.gravity_compensation=true")
    rest = Experiment.from_overrides(*SHORT, *held)
    at_rest = simulate_logs(rest.nominal, tmp_path, 1)[0]
    (tmp_path / "good").mkdir()
    good = simulate_logs(true_loop(short, **TRUE), tmp_path / "good", 1)[0]
    t, q = short.nominal.grid.t, np.zeros((short.nominal.grid.n_samples, 2))
    write_log(tmp_path / "period.csv", 2 * t, {"q": q, "v": q})
    write_log(tmp_path / "nan.csv", t, {"q": np.where(t[:, None] > 0.5, np.nan, q), "v": q})
    write_log(tmp_path / "short.csv", t[:500], {"q": q[:500], "v": q[:500]})
    cases = [
        ([at_rest, *held], "the data cannot identify K_1, K_2, J_1, J_2: they do not change the fitted signals"),
        ([good, "identify.params=[K,L1]"], "identify.params: 'L1' is not a parameter of the plant"),
        ([good, "identify.params=[K3]"], "'K3': the plant has joints 1 … 2"),
        ([good, "+identify.signals.dq=1e-3"], "has no measured dq"),
        ([tmp_path / "period.csv"], "sampling period 0.002 s"),
        ([tmp_path / "nan.csv"], "column 'q', row 1002: NaN"),
        ([tmp_path / "short.csv"], "500 samples per joint"),
    ]
    for args, expected in cases:
        code, err = cli(capsys, "identify", *SHORT, "--data", *map(str, args))
        assert code == 2, (args, err)
        assert err.count("\n") == 1 and expected in err, err


def test_parameters_that_move_the_signals_alike_are_refused():
    """Two columns 1e-5 apart (after scaling to unit norm): the condition number, about 1e5, is beyond
    identify.max_condition and the message names the combination; a column that moves nothing is refused
    by rank; independent columns pass with their condition number."""
    rng = np.random.default_rng(0)
    a, b, c = rng.standard_normal((3, 400))
    names = ["K_1", "J_1", "offset"]
    with pytest.raises(ConfigError, match=r"cannot tell apart K_1, J_1: .*condition number \d\.\d\de\+05.*"
                                          r"1\.00·K_1 − 1\.00·J_1"):
        check_identifiable(np.stack([a, 3 * (a + 1e-5 * b), c], axis=1), np.ones(3), names, 1e4, "here")
    with pytest.raises(ConfigError, match=r"cannot identify J_1: it does not change .* rank 2 of 3"):
        check_identifiable(np.stack([a, 1e-6 * b, b], axis=1), np.ones(3), names, 1e4, "here")
    assert 1 < check_identifiable(np.stack([a, b, a + b], axis=1) + np.eye(400, 3), np.ones(3), names, 1e4, "") < 1e4


def test_a_ros2_bag_identifies_as_its_parquet_log(short, tmp_path):
    """The noiseless trial recorded as a rosbag2 (MCAP, rosbags' own writer, the joints named in the reverse
    order, q and v on their own topics) gives K and J to 1e-6, as its Parquet log does."""
    pytest.importorskip("rosbags")
    from tests.io.test_rosbag import write_bag

    loop = true_loop(short, **TRUE)
    res = loop.simulate(loop.initial_state(), np.zeros((loop.grid.n_samples, 2)))
    stamps = 1_765_000_000_000_000_000 + np.rint(loop.grid.t * 1e9).astype(np.int64)
    write_bag(tmp_path / "bag", stamps, [{"names": ["b", "a"], "position": x[[1, 0]]} for x in res.x],
              [{"names": ["a", "b"], "effort": np.zeros(2)} for _ in stamps])
    exp = Experiment.from_overrides(*SHORT, "measured.joints=[a,b]")
    est, _ = identify_logs(exp, [tmp_path / "bag"])
    np.testing.assert_allclose(est.theta, TRUTH, rtol=1e-6)

from dataclasses import dataclass, replace

import numpy as np
import pytest

from flexilc.analysis.linearize import linearize_at_rest
from flexilc.config.compose import compose_config
from flexilc.errors import ConfigError
from flexilc.experiment.experiment import Experiment
from flexilc.plant import TwoLinkElastic
from flexilc.reference import CosineReference
from flexilc.sim import ClosedLoop, TimeGrid
from flexilc.sim.feedback import LinearFeedback
from tests.helpers.ode import two_link_trial


def test_default_closed_loop_is_stable(default_setup):
    """pd_link, v = 0: every linearisation along the reference has poles in the left half-plane,
    and a long hold after the move settles instead of growing."""
    loop = default_setup.nominal
    for q in loop.reference.sample(np.linspace(0, 3, 7))[0]:
        A, _ = linearize_at_rest(loop, q)
        assert np.linalg.eigvals(A).real.max() < -0.1
    long = ClosedLoop(loop.plant, loop.feedback, loop.reference, TimeGrid(dt=1e-3, T=40.0))
    res = long.simulate(long.initial_state(), np.zeros((long.grid.n_samples, 2)))
    assert res.ok
    dq = np.abs(res.x[:, 2:4])
    assert dq[-1000:].max() < 1e-3 * dq.max()


def test_paper_literal_feedback_is_unstable():
    loop = Experiment.from_config(compose_config(["feedback=paper_literal"])).nominal
    A, _ = linearize_at_rest(loop, loop.reference.sample(np.zeros(1))[0][0])
    assert np.linalg.eigvals(A).real.max() > 10
    res = loop.simulate(loop.initial_state(), np.zeros((loop.grid.n_samples, 2)))
    assert not res.ok and 0 < res.bad_sample < loop.grid.n_samples
    assert np.abs(res.x[res.bad_sample, :2]).max() > loop.q_bound


def test_rk4_is_fourth_order(default_setup):
    loop = default_setup.nominal
    finals = []
    for dt in (4e-3, 2e-3, 1e-3):
        lp = ClosedLoop(loop.plant, loop.feedback, loop.reference, TimeGrid(dt=dt, T=2.0))
        finals.append(lp.simulate(lp.initial_state(), np.zeros((lp.grid.n_samples, 2))).x[-1])
    ratio = np.linalg.norm(finals[0] - finals[1]) / np.linalg.norm(finals[1] - finals[2])
    assert 12 < ratio < 20


def test_first_trial_matches_an_independent_adaptive_integration(default_setup):
    """The compiled RK4 trial agrees with scipy's DOP853 on the NumPy model terms to 1e-7 rad."""
    loop = default_setup.nominal
    t = loop.grid.t[:2501]  # up to the kink at 2.5 s, where the adaptive step would need a restart
    x = two_link_trial(loop, t, lambda time: [s[0] for s in loop.reference.sample(np.array([time]))[:2]])
    res = loop.simulate(loop.initial_state(), np.zeros((loop.grid.n_samples, 2)))
    assert np.abs(x[:, :2] - res.x[:2501, :2]).max() < 1e-7


def test_v_shape_is_checked(default_setup):
    with pytest.raises(ValueError, match="shape"):
        default_setup.nominal.simulate(default_setup.nominal.initial_state(), np.zeros((10, 2)))


@dataclass(frozen=True)
class FakeArm:
    """A plant class that names no compiled ``accel``: the two-link arm's parameters and nothing more."""

    n_joints = 2

    def kernel_params(self):
        return TwoLinkElastic().kernel_params()


@dataclass(frozen=True)
class FakeReference(CosineReference):
    """The paper's move under another name, with no compiled ``evaluate`` of its own."""

    evaluate = None


def test_a_plant_or_reference_without_a_compiled_kernel_is_refused(tmp_path):
    """Never simulated with another class's physics or motion: a ConfigError naming the class, built directly
    or from a config (a plug-in option in a directory of its own on Hydra's search path)."""
    no_feedback = LinearFeedback(np.zeros((5, 2)), "none")
    with pytest.raises(ConfigError, match="plant FakeArm has no compiled kernel"):
        ClosedLoop(FakeArm(), no_feedback, CosineReference(), TimeGrid(1e-3, 0.1))
    with pytest.raises(ConfigError, match="reference FakeReference has no compiled `evaluate`"):
        ClosedLoop(TwoLinkElastic(), no_feedback, FakeReference(), TimeGrid(1e-3, 0.1))
    (tmp_path / "plant").mkdir()
    (tmp_path / "plant" / "fake_arm.yaml").write_text(f"_target_: {__name__}.FakeArm\n")
    with pytest.raises(ConfigError, match="plant FakeArm has no compiled kernel"):
        Experiment.from_overrides(f"hydra.searchpath=[file://{tmp_path}]", "plant=fake_arm")


def limited(loop, u_max) -> ClosedLoop:
    """``loop`` with its plant's drives limited to ``u_max`` (N·m per joint)."""
    return replace(loop, plant=replace(loop.plant, u_max=tuple(u_max)))


def test_the_drive_clips_the_torque_and_the_results_keep_the_commanded_one(default_setup):
    """Limits of 2 and 1.5 N·m (the feedback alone commands up to 13 / 11 N·m): the rotors accelerate as
    J ddθ = clip(u) − K(θ − q) − Fm dθ (central differences of dθ at samples saturated on both sides), the
    trial matches DOP853 with the clipped torque, and TrialResult.u is the commanded torque, beyond the limit."""
    base = default_setup.nominal
    loop = limited(base, (2.0, 1.5))
    assert loop.limited and loop.u_max.tolist() == [2.0, 1.5] and not base.limited and np.all(np.isinf(base.u_max))
    res = loop.simulate(loop.initial_state(), np.zeros((loop.grid.n_samples, 2)))
    assert res.ok
    over = np.abs(res.u) > loop.u_max
    assert over.mean(axis=0).min() > 0.3 and np.abs(res.u).max(axis=0).min() > 3.0
    assert np.array_equal(loop.applied(res.u), np.clip(res.u, -loop.u_max, loop.u_max))
    dt, K, J, n = loop.grid.dt, np.array(loop.plant.K), np.array(loop.plant.J), 2
    q, th, dth = res.x[:, :n], res.x[:, 2 * n:3 * n], res.x[:, 3 * n:]
    for i in range(n):
        j = np.flatnonzero(over[1:-1, i] & over[:-2, i] & over[2:, i]
                           & (np.sign(res.u[:-2, i]) == np.sign(res.u[2:, i])))[::97] + 1
        assert j.size > 5
        ddth = (dth[j + 1, i] - dth[j - 1, i]) / (2 * dt)
        expected = (np.sign(res.u[j, i]) * loop.u_max[i] - K[i] * (th[j, i] - q[j, i])) / J[i]
        assert np.abs(ddth - expected).max() < 1e-4 * np.abs(expected).max()
    t = loop.grid.t[:2501]
    x = two_link_trial(loop, t, lambda time: [s[0] for s in loop.reference.sample(np.array([time]))[:2]])
    assert np.abs(x[:, :2] - res.x[:2501, :2]).max() < 1e-6


def test_a_limit_that_never_binds_leaves_every_bit_unchanged(default_setup):
    """u_max = 1e9 N·m (finite: the clip compares and passes u on) gives the unlimited trial bit for bit."""
    base = default_setup.nominal
    v = np.random.default_rng(0).normal(0.0, 1.0, (base.grid.n_samples, 2))
    free, huge = (lp.simulate(lp.initial_state(), v) for lp in (base, limited(base, (1e9, 1e9))))
    for a, b in ((free.x, huge.x), (free.ddq, huge.ddq), (free.u, huge.u)):
        assert np.array_equal(a, b)


@pytest.mark.parametrize(("u_max", "message"), [
    ((30.0, 30.0, 30.0), r"plant.u_max has 3 entries but the arm has 2 joints.*\[30.0, 30.0, 30.0\]"),
    ((30.0, -1.0), r"plant.u_max\[1\] must be a positive number \(inf: no limit\), got -1.0"),
    ((0.0,), r"plant.u_max\[0\] must be a positive number.*got 0.0"),
])
def test_bad_limits_are_one_config_error_naming_the_value(u_max, message):
    with pytest.raises(ConfigError, match=message):
        TwoLinkElastic(u_max=u_max)

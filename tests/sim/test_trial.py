import numpy as np
import pytest
from scipy.integrate import solve_ivp

from flexilc.analysis.linearize import linearize_at_rest
from flexilc.config.compose import compose_config
from flexilc.experiment.experiment import Experiment
from flexilc.sim import ClosedLoop, TimeGrid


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
    plant, fb, ref = loop.plant, loop.feedback, loop.reference
    K, J = np.array(plant.K), np.array(plant.J)

    def rhs(t, x):
        q, dq, th, dth = x[:2], x[2:4], x[4:6], x[6:]
        qd, dqd, _ = (s[0] for s in ref.sample(np.array([t])))
        u = fb.torque(x, qd, dqd, np.zeros(2))
        ddq = np.linalg.solve(plant.mass_matrix(q), -plant.coriolis(q, dq) - plant.gravity(q) - K * (q - th))
        return np.concatenate([dq, ddq, dth, (u + K * (q - th)) / J])

    t = loop.grid.t[:2501]  # up to the kink at 2.5 s, where the adaptive step would need a restart
    sol = solve_ivp(rhs, (0, t[-1]), loop.initial_state(), method="DOP853", t_eval=t, rtol=1e-11, atol=1e-12)
    res = loop.simulate(loop.initial_state(), np.zeros((loop.grid.n_samples, 2)))
    assert np.abs(sol.y.T[:, :2] - res.x[:2501, :2]).max() < 1e-7


def test_v_shape_is_checked(default_setup):
    with pytest.raises(ValueError, match="shape"):
        default_setup.nominal.simulate(default_setup.nominal.initial_state(), np.zeros((10, 2)))


def test_a_plant_without_a_compiled_kernel_is_refused():
    """A registered plant class that names no `accel` is never simulated with the two-link physics."""
    from dataclasses import dataclass

    from flexilc.errors import ConfigError
    from flexilc.plant import PLANTS, TwoLinkElastic
    from flexilc.reference.cosine import CosineReference
    from flexilc.sim import ClosedLoop, TimeGrid
    from flexilc.sim.feedback import LinearFeedback

    @dataclass(frozen=True)
    class FakeArm:
        n_joints = 2

        def kernel_params(self):
            return TwoLinkElastic().kernel_params()

    PLANTS["fake_arm"] = FakeArm
    try:
        with pytest.raises(ConfigError, match="FakeArm has no compiled kernel"):
            ClosedLoop(FakeArm(), LinearFeedback(np.zeros((5, 2)), "none"), CosineReference(), TimeGrid(1e-3, 0.1))
        from tests.helpers.experiments import setup_for
        with pytest.raises(ConfigError, match="FakeArm has no compiled kernel"):
            setup_for("plant.model=fake_arm", "plant.m1=null", "plant.m2=null", "plant.L1=null", "plant.L2=null",
                      "plant.g=null", "plant.J=null", "plant.K=null", "plant.F1=null", "plant.Fm=null")
    finally:
        del PLANTS["fake_arm"]

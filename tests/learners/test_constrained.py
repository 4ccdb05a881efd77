"""The constrained norm-optimal update: the box-constrained LQ against dense solutions, and the learner."""

import numpy as np
import pytest
from scipy.optimize import LinearConstraint, minimize

from flexilc.learners.constrained import TorqueQP, feedback_map
from flexilc.learners.limits import OWN
from flexilc.learners.riccati import norm_optimal_step
from flexilc.run.driver import run_trials
from flexilc.sim.feedback import link_pd, motor_pd
from flexilc.sim.ltv import TrialModel
from tests.helpers.experiments import setup_for
from tests.helpers.groups import PAPER_ARM_JACOBIANS
from tests.helpers.lti import dense_G

N, NX, N_IN = 30, 4, 2


def ltv_model(rng) -> TrialModel:
    """A stable time-varying system: a different Φ_j, Γ_j at every step."""
    Phi = rng.normal(size=(N - 1, NX, NX))
    Phi *= 0.9 / np.abs(np.linalg.eigvals(Phi)).max(axis=1)[:, None, None]
    C = np.zeros((N_IN, NX))
    C[:, :N_IN] = np.eye(N_IN)
    return TrialModel(Phi=Phi, Gamma=rng.normal(size=(N - 1, NX, N_IN)), C=C, trajectory=None)


def dense_problem(m: TrialModel, e, w_e, w_dv, F, u):
    """The QP in Δv alone on the lifted matrices: Hessian H, gradient g, and the torque map u + T Δv."""
    G = dense_G(m)
    S = np.column_stack([m.state_change(d.reshape(N, N_IN)).ravel() for d in np.eye(N * N_IN)])  # δx = S Δv
    T = np.kron(np.eye(N), F) @ S + np.eye(N * N_IN)
    We, Wv = np.tile(w_e, N), np.tile(w_dv, N)
    return G.T @ (We[:, None] * G) + np.diag(Wv), -G.T @ (We * e.ravel()), T


@pytest.fixture
def case(rng):
    m = ltv_model(rng)
    return m, rng.normal(size=(N, N_IN)), np.array([1.0, 2.0]), np.array([1e-2, 3e-2]), rng.normal(size=(N_IN, NX)), \
        rng.normal(size=(N, N_IN))


def test_without_active_limits_the_update_is_the_riccati_step(case):
    m, e, w_e, w_dv, F, u = case
    step = norm_optimal_step(m, e, w_e, w_dv)
    loose = TorqueQP(w_e, w_dv, F, np.full(2, 1e6)).solve(m, e, u)
    unlimited = TorqueQP(w_e, w_dv, F, np.full(2, np.inf)).solve(m, e, u)
    for sol in (loose, unlimited):
        assert sol.solved and sol.active == 0 and sol.iterations == 1
        np.testing.assert_allclose(sol.dv, step, rtol=0, atol=1e-12 * np.abs(step).max())


def test_active_limits_give_the_kkt_point_of_the_dense_qp(case):
    m, e, w_e, w_dv, F, u = case
    u_max = np.array([1.5, np.inf])  # one joint limited, the other not
    sol = TorqueQP(w_e, w_dv, F, u_max).solve(m, e, u)
    assert sol.solved and sol.active > 3
    H, g, T = dense_problem(m, e, w_e, w_dv, F, u)
    dv = sol.dv.ravel()
    torque = u.ravel() + T @ dv
    limits = np.tile(u_max, N)
    assert np.all(np.abs(torque) <= limits + 1e-10)
    act = np.flatnonzero(np.abs(torque) >= limits - 1e-9)
    # KKT on the dense matrices: H dv + g + T_Aᵀ μ = 0 with μ·sign(torque) ≥ 0 on the active rows
    mu = np.linalg.lstsq(T[act].T, -(H @ dv + g), rcond=None)[0]
    np.testing.assert_allclose(T[act].T @ mu, -(H @ dv + g), atol=1e-9 * np.abs(g).max())
    assert np.all(mu * np.sign(torque[act]) >= -1e-12)
    # and an interior-point solve of the same dense QP finds the same Δv
    ref = minimize(lambda d: 0.5 * d @ H @ d + g @ d, np.zeros(N * N_IN), jac=lambda d: H @ d + g, hess=lambda d: H,
                   method="trust-constr", constraints=[LinearConstraint(T[::2], -1.5 - u[:, 0], 1.5 - u[:, 0])],
                   options={"gtol": 1e-12, "xtol": 1e-14, "maxiter": 5000})
    np.testing.assert_allclose(ref.x, dv, atol=1e-6 * np.abs(dv).max())
    unconstrained = norm_optimal_step(m, e, w_e, w_dv).ravel()
    assert np.abs(u.ravel() + T @ unconstrained)[::2].max() > 1.5 + 0.1  # the limit does bind


def test_a_warm_start_from_the_solution_settles_at_once(case):
    m, e, w_e, w_dv, F, u = case
    qp = TorqueQP(w_e, w_dv, F, np.array([1.5, np.inf]))
    first, again = qp.solve(m, e, u), qp.solve(m, e, u)
    assert first.iterations > 1 and again.iterations == 1
    np.testing.assert_array_equal(first.dv, again.dv)


def test_an_unsettled_active_set_is_reported_not_solved(case):
    m, e, w_e, w_dv, F, u = case
    sol = TorqueQP(w_e, w_dv, F, np.array([1.5, 2.0]), max_iter=1).solve(m, e, u)
    assert not sol.solved and "did not settle in 1 iterations" in sol.status


@pytest.mark.parametrize("law", [link_pd([400, 300], [40, 30], [2, 1]), motor_pd([800, 600], [20, 10])])
def test_feedback_map_is_the_kernel_laws_state_gain(rng, law):
    F = feedback_map(law, 8)
    x, dx = rng.normal(size=8), rng.normal(size=8)
    qd, dqd, v = rng.normal(size=2), rng.normal(size=2), rng.normal(size=2)
    np.testing.assert_allclose(law.torque(x + dx, qd, dqd, v) - law.torque(x, qd, dqd, v), F @ dx, atol=1e-12)


@PAPER_ARM_JACOBIANS
def test_the_constrained_learner_keeps_the_commanded_torque_within_the_limits():
    limited = setup_for("learner=norm_optimal", "plant.u_max=[20,20]", "sim.T=1.0")
    free = setup_for("learner=norm_optimal", "sim.T=1.0")
    assert limited.learner.limit_rule == OWN and free.learner._qp is None
    h_lim, h_free = (run_trials(exp.loop, exp.learner, exp.scenario, 3, 0) for exp in (limited, free))
    assert np.abs(h_free.u).max() > 25  # without the limit the learned torque goes beyond 20 N·m
    assert np.abs(h_lim.u).max() <= 20 + 1e-6
    assert np.all(h_lim.max_abs("e_q")[-1] < 0.02 * h_lim.max_abs("e_q")[0])


@pytest.mark.parametrize("learner", ["norm_optimal", "first_order", "gradient"])
def test_learner_constraints_errors_name_the_value(learner):
    from flexilc.errors import ConfigError

    with pytest.raises(ConfigError, match=r"learner.constraints must be one of auto, on, off, got 'maybe'"):
        setup_for(f"learner={learner}", "learner.constraints=maybe", "plant.u_max=[30,30]")
    with pytest.raises(ConfigError, match=r"learner.constraints=on but the plant has no torque limit \(set plant.u_max"):
        setup_for(f"learner={learner}", "learner.constraints=on")


def test_the_limits_preset_is_the_paper_arm_at_30_nm_with_the_constrained_learner():
    exp = setup_for("experiment=limits_paper_arm")
    np.testing.assert_array_equal(exp.loop.u_max, [30.0, 30.0])
    np.testing.assert_array_equal(exp.nominal.u_max, [30.0, 30.0])
    assert exp.learner.limit_rule == OWN and exp.trials == 10 and exp.scenario.name == "nominal"
    assert setup_for("experiment=limits_paper_arm", "learner.constraints=off").learner.limit_rule == "drive"

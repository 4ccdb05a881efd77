"""Norm-optimal and gradient ILC: exact-model cases on an LTI plant, and the nonlinear arm."""

import numpy as np
import pytest

from flexilc.errors import ConfigError
from flexilc.learners import GradientILC, NormOptimalILC
from flexilc.run.driver import run_trials
from tests.helpers.experiments import setup_for
from tests.helpers.groups import PAPER_ARM_JACOBIANS
from tests.helpers.lti import dense_G, lti_model


@pytest.fixture(scope="module")
def nominal():
    return setup_for().nominal


def on_exact_model(learner, m, e1, trials):
    """Run ``learner`` against the LTI model ``m`` itself: e_k = e_1 − G v_k; returns ‖e_k‖₂."""
    learner.model_for = lambda v: m
    v, norms = np.zeros_like(e1), []
    for _ in range(trials):
        e = e1 - m.apply(v)
        norms.append(np.linalg.norm(e))
        v = learner.next_input([v], [np.stack([e, 0 * e, 0 * e])])
    return np.array(norms)


@pytest.mark.parametrize("make", [lambda loop: NormOptimalILC(model=loop, w_e=[1.0, 1.0], w_dv=[1e-3, 1e-3]),
                                  lambda loop: GradientILC(model=loop, w_e=[1.0, 1.0])])
def test_error_norm_never_increases_with_an_exact_model(rng, nominal, make):
    m = lti_model(rng)
    norms = on_exact_model(make(nominal), m, rng.normal(size=(40, 2)), 15)
    assert np.all(np.diff(norms) <= 1e-12 * norms[0]) and norms[-1] < 0.9 * norms[0]


def test_gradient_step_is_beta_times_G_transpose_W_e(rng, nominal):
    m = lti_model(rng)
    e = rng.normal(size=(40, 2))
    w_e = np.array([2.0, 0.5])
    step = GradientILC(model=nominal, w_e=w_e, beta=0.3).step(m, e)
    G = dense_G(m)
    np.testing.assert_allclose(step.ravel(), 0.3 * G.T @ (np.tile(w_e, 40) * e.ravel()), atol=1e-12)
    exact = GradientILC(model=nominal, w_e=w_e).step(m, e)  # exact line search minimises the predicted error
    d = exact.ravel() / np.linalg.norm(exact)
    err = lambda s: np.sum(np.tile(w_e, 40) * (e.ravel() - s * G @ d) ** 2)  # noqa: E731
    s_star = np.linalg.norm(exact)
    assert err(s_star) <= min(err(0.99 * s_star), err(1.01 * s_star))


@PAPER_ARM_JACOBIANS
def test_norm_optimal_learns_the_nonlinear_arm_in_a_few_trials():
    s = setup_for("learner=norm_optimal")
    h = run_trials(s.loop, s.learner, s.scenario, 5, 0)
    assert np.all(h.max_abs("e_q")[-1] <= 1e-3) and np.all(h.rms("e_q")[-1] <= 1e-4)
    assert np.all(h.max_abs("e_q")[0] > 0.2)  # trial 1 runs with v = 0


@PAPER_ARM_JACOBIANS
def test_gradient_lowers_the_error_norm_in_every_trial():
    for scenario in ("nominal", "initial_error"):
        s = setup_for("learner=gradient", f"scenario={scenario}")
        h = run_trials(s.loop, s.learner, s.scenario, 10, 0)
        norms = np.linalg.norm(h.errors[:, 0].reshape(10, -1), axis=1)
        assert np.all(np.diff(norms) < 0), (scenario, norms)


@pytest.mark.parametrize("override, named", [("learner.w_dv=[0,1e-8]", "learner.w_dv"),
                                             ("learner.linearize=sometimes", "learner.linearize"),
                                             ("learner.gain=1.5", "learner.gain"),
                                             ("learner.w_e=[1,1,1]", "learner.w_e"),
                                             ("learner.w_e=[0]", "learner.w_e")])
def test_bad_model_based_settings_name_the_key(override, named):
    with pytest.raises(ConfigError, match=named.replace(".", r"\.")):
        setup_for("learner=norm_optimal", override)


@PAPER_ARM_JACOBIANS
def test_linearize_once_reuses_one_model_and_still_learns(monkeypatch):
    import flexilc.learners.model_based as mb

    calls = []
    real = mb.linearize_trial
    monkeypatch.setattr(mb, "linearize_trial", lambda *a, **k: calls.append(1) or real(*a, **k))
    s = setup_for("learner=norm_optimal", "learner.linearize=once")
    h = run_trials(s.loop, s.learner, s.scenario, 4, 0)
    assert len(calls) == 1 and np.all(h.max_abs("e_q")[-1] < 1e-3)

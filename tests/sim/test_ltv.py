"""The LTV trial model: recursions against the dense lifted matrices, and against the simulator."""

import numpy as np

from flexilc.sim.ltv import linearize_trial
from tests.helpers.experiments import setup_for
from tests.helpers.lti import dense_G, lti_model


def test_forward_and_adjoint_passes_are_G_and_its_transpose(rng):
    m = lti_model(rng)
    G = dense_G(m)
    dv, w = rng.normal(size=(40, 2)), rng.normal(size=(40, 2))
    np.testing.assert_allclose(m.apply(dv).ravel(), G @ dv.ravel(), atol=1e-12)
    np.testing.assert_allclose(m.adjoint(w).ravel(), G.T @ w.ravel(), atol=1e-12)
    assert np.all(G[:2] == 0) and np.allclose(np.triu(G, 1), 0)  # strictly causal (no feedthrough)


def test_linearisation_predicts_the_simulated_change():
    loop = setup_for().nominal
    N = loop.grid.n_samples
    x0, v = loop.initial_state(), np.zeros((N, 2))
    m = linearize_trial(loop, x0, v)
    dv = np.outer(np.sin(np.linspace(0, 3, N)), [0.5, -0.3])
    actual = loop.simulate(x0, v + dv).x[:, :2] - m.trajectory.x[:, :2]
    predicted = m.apply(dv)
    assert np.abs(actual - predicted).max() < 1e-3 * np.abs(actual).max()

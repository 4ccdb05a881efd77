"""The LTV trial model: recursions against the dense lifted matrices, and against the simulator."""

import numpy as np
import pytest

from flexilc.sim.ltv import TrialModel, linearize_trial
from tests.conftest import setup_for


def lti_model(rng, N=40, nx=4, n=2):
    """A stable discrete LTI system as a TrialModel (the same Φ, Γ at every step)."""
    A = rng.normal(size=(nx, nx))
    A *= 0.9 / max(abs(np.linalg.eigvals(A)))
    B = rng.normal(size=(nx, n))
    C = np.zeros((n, nx))
    C[:, :n] = np.eye(n)
    return TrialModel(Phi=np.repeat(A[None], N - 1, 0), Gamma=np.repeat(B[None], N - 1, 0), C=C, trajectory=None)


def dense_G(m: TrialModel) -> np.ndarray:
    """Lifted G (N·n × N·n), built column by column from the model's own definition."""
    N, n = m.n_samples, m.Gamma.shape[2]
    G = np.zeros((N * n, N * n))
    for i in range(N - 1):
        for c in range(n):
            x = m.Gamma[i][:, c].copy()
            for j in range(i + 1, N):
                G[j * n:(j + 1) * n, i * n + c] = m.C @ x
                if j < N - 1:
                    x = m.Phi[j] @ x
    return G


def test_forward_and_adjoint_passes_are_G_and_its_transpose(rng):
    m = lti_model(rng)
    G = dense_G(m)
    dv, w = rng.normal(size=(40, 2)), rng.normal(size=(40, 2))
    np.testing.assert_allclose(m.apply(dv).ravel(), G @ dv.ravel(), atol=1e-12)
    np.testing.assert_allclose(m.adjoint(w).ravel(), G.T @ w.ravel(), atol=1e-12)
    assert np.all(G[:2] == 0) and np.allclose(np.triu(G, 1), 0)  # strictly causal (no feedthrough)


@pytest.mark.parametrize("w_e, w_dv", [((1.0, 1.0), (1e-2, 1e-2)), ((2.0, 0.5), (1e-4, 3e-3))])
def test_riccati_update_equals_the_closed_form(rng, w_e, w_dv):
    m = lti_model(rng)
    G = dense_G(m)
    We, Wv = np.diag(np.tile(w_e, 40)), np.diag(np.tile(w_dv, 40))
    e = rng.normal(size=(40, 2))
    closed = np.linalg.solve(G.T @ We @ G + Wv, G.T @ We @ e.ravel())
    np.testing.assert_allclose(m.norm_optimal_step(e, np.array(w_e), np.array(w_dv)).ravel(), closed, atol=1e-9)


def test_linearisation_predicts_the_simulated_change():
    loop = setup_for().nominal
    N = loop.grid.n_samples
    x0, v = loop.initial_state(), np.zeros((N, 2))
    m = linearize_trial(loop, x0, v)
    dv = np.outer(np.sin(np.linspace(0, 3, N)), [0.5, -0.3])
    actual = loop.simulate(x0, v + dv).x[:, :2] - m.trajectory.x[:, :2]
    predicted = m.apply(dv)
    assert np.abs(actual - predicted).max() < 1e-3 * np.abs(actual).max()

"""A small discrete LTI system as a :class:`~flexilc.sim.ltv.TrialModel`, and its dense lifted G."""

import numpy as np

from flexilc.sim.ltv import TrialModel


def lti_model(rng, N=40, nx=4, n=2) -> TrialModel:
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

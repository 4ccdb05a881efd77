"""The norm-optimal input change on a linearised trial model, by a Riccati recursion (the step of
:class:`flexilc.learners.model_based.NormOptimalILC`).

Reference: N. Amann, D. H. Owens, E. Rogers, "Iterative learning control for discrete-time systems
with exponential rate of convergence", IEE Proc. Control Theory Appl. 143(2), 1996.
"""

from __future__ import annotations

import numpy as np

from flexilc.sim.ltv import TrialModel


def norm_optimal_step(model: TrialModel, e: np.ndarray, w_e: np.ndarray, w_dv: np.ndarray) -> np.ndarray:
    """The input change minimising ‖e − G·dv‖²_Wₑ + ‖dv‖²_Wᵥ, G the lifted map of ``model``.

    Equal to (GᵀWₑG + Wᵥ)⁻¹GᵀWₑe, computed by a backward Riccati recursion and a forward
    pass of the LTV model (an LQ tracking problem), never forming G.

    Parameters
    ----------
    model : TrialModel
        The trial map linearised along a trial, N samples, n inputs, nx states.
    e : ndarray, shape (N, n)
        The error to remove, rad.
    w_e : ndarray, shape (n,)
        Error weight per joint, 1/rad² (Wₑ = diag over samples).
    w_dv : ndarray, shape (n,)
        Input-change weight per joint, 1/(N·m)², > 0.

    Returns
    -------
    ndarray, shape (N, n)
        dv, N·m (zero at the last sample, which no error depends on).
    """
    N, nx = model.n_samples, model.Phi.shape[1]
    n = model.Gamma.shape[2]
    Q, R, C = np.diag(w_e), np.diag(w_dv), model.C
    CtQC = C.T @ Q @ C
    K = np.empty((N - 1, n, nx))
    kff = np.empty((N - 1, n))
    P = CtQC.copy()
    s = C.T @ Q @ e[N - 1]
    for j in range(N - 2, -1, -1):
        Phi, Gam = model.Phi[j], model.Gamma[j]
        PG = P @ Gam
        S = R + Gam.T @ PG
        K[j] = np.linalg.solve(S, PG.T @ Phi)
        kff[j] = np.linalg.solve(S, Gam.T @ s)
        closed = Phi - Gam @ K[j]
        s = C.T @ Q @ e[j] + closed.T @ s
        P = CtQC + Phi.T @ P @ closed
        P = 0.5 * (P + P.T)
    dv = np.zeros((N, n))
    x = np.zeros(nx)
    for j in range(N - 1):
        dv[j] = kff[j] - K[j] @ x
        x = model.Phi[j] @ x + model.Gamma[j] @ dv[j]
    return dv

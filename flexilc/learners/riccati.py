"""The norm-optimal input change on a linearised trial model, by a Riccati recursion (the step of
:class:`flexilc.learners.model_based.NormOptimalILC`).

Reference: N. Amann, D. H. Owens, E. Rogers, "Iterative learning control for discrete-time systems
with exponential rate of convergence", IEE Proc. Control Theory Appl. 143(2), 1996.
"""

from __future__ import annotations

import numpy as np

from flexilc.jit import njit_cached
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
    Q, R, C = np.diag(w_e), np.diag(w_dv), np.ascontiguousarray(model.C, dtype=float)
    return _lq_tracking(np.ascontiguousarray(model.Phi), np.ascontiguousarray(model.Gamma), C, Q, R,
                        np.ascontiguousarray(e, dtype=float))


@njit_cached()
def _lq_tracking(Phi, Gamma, C, Q, R, e):  # pragma: no cover - compiled
    """:func:`norm_optimal_step`'s recursion on the arrays of the model (Phi (N−1, nx, nx), Gamma (N−1, nx, n),
    C (n, nx)), the weights Q = diag(w_e), R = diag(w_dv) and the error e (N, n), compiled (0.46 s per
    update in Python on the paper's arm: 3000 steps of small matrix products)."""
    N, n, nx = e.shape[0], Gamma.shape[2], Phi.shape[1]
    CtQ = C.T @ Q
    CtQC = CtQ @ C
    K = np.empty((N - 1, n, nx))
    kff = np.empty((N - 1, n))
    P = CtQC.copy()
    s = CtQ @ e[N - 1]
    for j in range(N - 2, -1, -1):
        Phi_j, Gam = Phi[j], Gamma[j]
        PG = P @ Gam
        S = R + Gam.T @ PG
        K[j] = np.linalg.solve(S, PG.T @ Phi_j)
        kff[j] = np.linalg.solve(S, Gam.T @ s)
        closed = Phi_j - Gam @ K[j]
        s = CtQ @ e[j] + closed.T @ s
        P = CtQC + Phi_j.T @ P @ closed
        P = 0.5 * (P + P.T)
    dv = np.zeros((N, n))
    x = np.zeros(nx)
    for j in range(N - 1):
        dv[j] = kff[j] - K[j] @ x
        x = Phi[j] @ x + Gamma[j] @ dv[j]
    return dv

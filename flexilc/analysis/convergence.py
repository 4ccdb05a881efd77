"""Convergence of the lifted input-error recursion δv_{k+1} = Σ_i M_i δv_{k+1−i}.

Asymptotic convergence holds iff the block companion matrix

    𝒜 = [[M_1, M_2, …, M_p], [I, 0, …, 0], …, [0, …, I, 0]]

has spectral radius ρ < 1. These matrices are strongly non-normal, and a dense eigenvalue
solver on a matrix of size 10⁴ returns wrong eigenvalues. So:

* when every M_i is block lower triangular in time (a causal plant without Q-filter and
  with lead ≤ 1), 𝒜 is block triangular after a permutation and its eigenvalues are those
  of the small companions of the diagonal time blocks, A_i − B_i H_jj (exact);
* otherwise (zero-phase Q-filter or a longer lead make M_i non-causal) the few eigenvalues
  of largest modulus are found by Arnoldi iteration (ARPACK) on 𝒜 as an operator, and
  ρ ≤ ‖M_1‖₂ is checked for p = 1.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from scipy.sparse.linalg import LinearOperator, eigs, svds

from flexilc.analysis.lifted import LiftedModel, LTVLifted, OneTrialMaps
from flexilc.learners import HigherOrderILC


def small_companion(blocks: list[np.ndarray]) -> np.ndarray:
    """Block companion [[a_1 … a_p], [I 0 …], …] of p square blocks (n × n); shape (pn, pn)."""
    p, n = len(blocks), blocks[0].shape[0]
    C = np.zeros((p * n, p * n), dtype=np.result_type(*blocks))
    C[:n] = np.hstack(blocks)
    if p > 1:
        C[n:, :-n] = np.eye((p - 1) * n)
    return C


def recursion_blocks(learner: HigherOrderILC, H: np.ndarray, q: float = 1.0) -> list[np.ndarray]:
    """q·(A_i − B_i H) for i = 1…p, the n × n blocks of eq. 7's recursion for a plant block H (n × n)."""
    return [q * (np.diag(learner.A[i]) - np.diag(learner.B[i]) @ H) for i in range(learner.order)]


def spectral_radius(maps: OneTrialMaps) -> dict:
    """ρ(𝒜) and how it was computed; see the module docstring."""
    learner = maps.learner
    if maps.is_causal():
        rho, worst_j = 0.0, 0
        for j, Hjj in enumerate(maps.diagonal_blocks()):
            r = float(np.abs(np.linalg.eigvals(small_companion(recursion_blocks(learner, Hjj)))).max())
            if r > rho:
                rho, worst_j = r, j
        return {"value": rho, "method": "block-triangular: eigenvalues of the diagonal time blocks (exact)",
                "worst_sample": worst_j}
    size, p = maps.model.size, learner.order

    def matvec(z):
        z = np.asarray(z).ravel()
        parts = [z[i * size:(i + 1) * size] for i in range(p)]
        top = sum(maps.apply(i, parts[i]) for i in range(p))
        return np.concatenate([top, *parts[:-1]])

    op = LinearOperator((p * size, p * size), matvec=matvec, dtype=float)
    vals = eigs(op, k=min(6, p * size - 2), which="LM", tol=1e-9, maxiter=5000, return_eigenvectors=False,
                v0=np.random.default_rng(0).standard_normal(p * size))
    out = {"value": float(np.abs(vals).max()), "method": "Arnoldi (ARPACK) on the lifted companion operator; "
           "the maps are non-causal (Q-filter or lead), so the triangular structure does not apply",
           "leading_eigenvalues": [complex(v) for v in sorted(vals, key=abs, reverse=True)[:4]]}
    return out


def one_trial_norm(maps: OneTrialMaps) -> float:
    """‖M_1‖₂, the largest singular value of the first-order one-trial map."""
    size = maps.model.size
    op = LinearOperator((size, size), matvec=lambda x: maps.apply(0, np.ravel(x)),
                        rmatvec=lambda y: maps.apply_t(0, np.ravel(y)), dtype=float)
    return float(svds(op, k=1, which="LM", return_singular_vectors=False, tol=1e-8,
                      random_state=np.random.default_rng(0))[0])


def predict_errors(learner: HigherOrderILC, model: LiftedModel | LTVLifted, eps_1: np.ndarray, e_q_1: np.ndarray,
                   trials: int, on_trial: Callable[[int], None] | None = None) -> dict:
    """Error norms that the linear model predicts for trials 1…K.

    Parameters
    ----------
    eps_1, e_q_1 : ndarray, shape (N, n)
        Learning error ε and link-angle error of trial 1 (v_1 = 0, the linearisation point).
    trials : int
        K.
    on_trial : callable, optional
        ``on_trial(k)`` after each predicted trial k (1-based), for progress.

    Returns
    -------
    dict
        ``max_abs_e_q`` (K, n), ``norm_e_q`` (K,) the 2-norm over the whole trial, rad, and
        ``norm_eps`` (K,).
    """
    N, n = eps_1.shape
    vs, epss, max_abs, norm_q, norm_eps = [], [], [], [], []
    v = np.zeros((N, n))
    for k in range(1, trials + 1):
        eps = eps_1 - model.H_mv(v.ravel()).reshape(N, n)
        e_q = e_q_1 - model.Gq_mv(v.ravel()).reshape(N, n)
        max_abs.append(np.abs(e_q).max(axis=0))
        norm_q.append(float(np.linalg.norm(e_q)))
        norm_eps.append(float(np.linalg.norm(eps)))
        vs.insert(0, v)
        epss.insert(0, eps)
        v = learner.update(vs[: learner.order], epss[: learner.order])
        del vs[learner.order:], epss[learner.order:]
        if on_trial is not None:
            on_trial(k)
    return {"max_abs_e_q": np.array(max_abs), "norm_e_q": np.array(norm_q), "norm_eps": np.array(norm_eps)}

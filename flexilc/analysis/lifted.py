"""Lifted (trial-domain) description of a learner on a plant.

Signals of one trial are stacked time-major: index ``j * n + i`` for sample j and joint i,
the same order as ``v.ravel()`` for ``v`` of shape (N, n).

Along a trajectory (default: the first trial, v = 0, nominal plant), the lifted Jacobian
of the learner's error channel with respect to the sampled learning input,

    H = ∂ε/∂v  (N·n × N·n),   ε = lead-shifted (w_q e_q + w_dq e_dq + w_ddq e_ddq),

is computed by central differences through the compiled kernel, column by column, with
the full coupling between joints. The law of eq. 7 then acts on the input error
δv_k = v_k − v_∞ as δv_{k+1} = Σ_i M_i δv_{k+1−i} with M_i = 𝒬 (A_i − B_i H).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from flexilc.errors import DivergenceError
from flexilc.learners import HigherOrderILC
from flexilc.learners.higher_order import shift_lead
from flexilc.sim import ClosedLoop


@dataclass
class LiftedModel:
    """Lifted Jacobians along one trajectory.

    Attributes
    ----------
    G_q : ndarray, shape (N·n, N·n)
        ∂q/∂v, rad per N·m.
    H : ndarray, shape (N·n, N·n)
        ∂ε/∂v of the learner's error channel (with its lead); ε decreases by H δv.
    n : int
        Number of joints.
    """

    G_q: np.ndarray
    H: np.ndarray
    n: int

    @property
    def size(self) -> int:
        return self.H.shape[0]

    @property
    def n_samples(self) -> int:
        return self.size // self.n


def lifted_model(loop: ClosedLoop, learner: HigherOrderILC, x0: np.ndarray, v: np.ndarray,
                 h: float = 1e-2, on_sample: Callable[[int], None] | None = None) -> LiftedModel:
    """Central-difference lifted Jacobians of q and of the learner's channel ε around (x0, v).

    Parameters
    ----------
    loop : ClosedLoop
        Plant under feedback (the nominal model for a design check).
    learner : HigherOrderILC
        Supplies the error channel weights and the lead.
    x0 : ndarray, shape (4n,)
        Initial state of the trajectory.
    v : ndarray, shape (N, n)
        Learning input of the trajectory, N·m.
    h : float
        Perturbation of one input sample, N·m.
    on_sample : callable, optional
        Called with j after the columns of input sample j are done (progress).
    """
    N, n = v.shape
    w_q, w_dq, w_ddq = learner.error.weights
    Gq_t = np.empty((N * n, N * n))   # row = input index, column = output index (transposed)
    H_t = np.empty((N * n, N * n))
    v_pert = v.astype(float).copy()
    for j in range(N):
        for i in range(n):
            v_pert[j, i] = v[j, i] + h
            plus = loop.simulate(x0, v_pert)
            v_pert[j, i] = v[j, i] - h
            minus = loop.simulate(x0, v_pert)
            v_pert[j, i] = v[j, i]
            if not (plus.ok and minus.ok):
                bad = plus.bad_sample if not plus.ok else minus.bad_sample
                raise DivergenceError(1, float(loop.grid.t[bad]), f"perturbing input sample {j} by ±{h} N·m "
                                      "left the admissible set; the trajectory is too close to the bound to linearise")
            dq = (plus.x[:, :n] - minus.x[:, :n]) / (2 * h)
            ddq_rate = (plus.x[:, n:2 * n] - minus.x[:, n:2 * n]) / (2 * h)
            dddq = (plus.ddq - minus.ddq) / (2 * h)
            Gq_t[j * n + i] = dq.ravel()
            # ε = w·(desired − measured): its sensitivity is minus the signals' sensitivity
            H_t[j * n + i] = shift_lead(w_q * dq + w_dq * ddq_rate + w_ddq * dddq, learner.lead).ravel()
        if on_sample is not None:
            on_sample(j)
    return LiftedModel(G_q=Gq_t.T, H=H_t.T, n=n)


def q_filter_matrix(learner: HigherOrderILC, N: int) -> np.ndarray | None:
    """The learner's zero-phase Q-filter as an N × N matrix acting along time, or None."""
    if learner.q_filter is None:
        return None
    return learner.q_filter(np.eye(N))


class OneTrialMaps:
    """The maps M_i = 𝒬(A_i − B_i H) of the input-error recursion, applied without forming them.

    ``apply(i, x)`` computes M_i x and ``apply_t(i, y)`` computes M_iᵀ y, for lifted vectors of
    length N·n (time-major).
    """

    def __init__(self, learner: HigherOrderILC, model: LiftedModel):
        self.learner, self.model = learner, model
        self.Q = q_filter_matrix(learner, model.n_samples)

    def _q(self, x: np.ndarray, transpose: bool = False) -> np.ndarray:
        if self.Q is None:
            return x
        X = x.reshape(-1, self.model.n)
        return ((self.Q.T if transpose else self.Q) @ X).ravel()

    def _diag(self, gains: np.ndarray, x: np.ndarray) -> np.ndarray:
        return (x.reshape(-1, self.model.n) * gains).ravel()

    def apply(self, i: int, x: np.ndarray) -> np.ndarray:
        A, B = self.learner.A[i], self.learner.B[i]
        return self._q(self._diag(A, x) - self._diag(B, self.model.H @ x))

    def apply_t(self, i: int, y: np.ndarray) -> np.ndarray:
        A, B = self.learner.A[i], self.learner.B[i]
        z = self._q(y, transpose=True)
        return self._diag(A, z) - self.model.H.T @ self._diag(B, z)

    def is_causal(self, tol: float = 0.0) -> bool:
        """True when every M_i is block lower triangular in time (no Q-filter, H causal)."""
        if self.Q is not None:
            return False
        n = self.model.n
        N = self.model.n_samples
        H = self.model.H.reshape(N, n, N, n)
        upper = np.triu(np.abs(H).max(axis=(1, 3)), k=1)
        return bool(upper.max() <= tol)

    def diagonal_blocks(self) -> np.ndarray:
        """H_jj, the n × n diagonal time blocks of H; shape (N, n, n)."""
        n, N = self.model.n, self.model.n_samples
        H = self.model.H.reshape(N, n, N, n)
        return np.stack([H[j, :, j, :] for j in range(N)])

"""Lifted (trial-domain) description of a learner on a plant.

Signals of one trial are stacked time-major: index ``j * n + i`` for sample j and joint i,
the same order as ``v.ravel()`` for ``v`` of shape (N, n).

Along a trajectory (default: the first trial, v = 0, nominal plant), the lifted Jacobian
of the learner's error channel with respect to the sampled learning input,

    H = ∂ε/∂v  (N·n × N·n),   ε = lead-shifted (w_q e_q + w_dq e_dq + w_ddq e_ddq),

comes from the LTV linearisation of the RK4 trial map (:mod:`flexilc.sim.ltv`, the same one
the model-based learners use) and is applied by forward and adjoint recursions, never formed
(:class:`LTVLifted`). :class:`LiftedModel` holds dense matrices, for small analytic cases.
The law of eq. 7 then acts on the input error δv_k = v_k − v_∞ as
δv_{k+1} = Σ_i M_i δv_{k+1−i} with M_i = 𝒬 (A_i − B_i H).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from flexilc.errors import DivergenceError, LearnerError
from flexilc.learners import HigherOrderILC
from flexilc.learners.higher_order import shift_lead
from flexilc.sim import ClosedLoop
from flexilc.sim.ltv import TrialModel, linearize_trial


@dataclass
class LiftedModel:
    """Dense lifted Jacobians (small cases and tests).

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

    def H_mv(self, x: np.ndarray) -> np.ndarray:
        """H x for a lifted vector x (length N·n)."""
        return self.H @ x

    def H_rmv(self, y: np.ndarray) -> np.ndarray:
        """Hᵀ y."""
        return self.H.T @ y

    def Gq_mv(self, x: np.ndarray) -> np.ndarray:
        """G_q x."""
        return self.G_q @ x

    def is_causal(self, tol: float = 0.0) -> bool:
        """True when H is block lower triangular in time."""
        N, n = self.n_samples, self.n
        upper = np.triu(np.abs(self.H.reshape(N, n, N, n)).max(axis=(1, 3)), k=1)
        return bool(upper.max() <= tol)

    def diagonal_blocks(self) -> np.ndarray:
        """H_jj, the n × n diagonal time blocks of H; shape (N, n, n)."""
        N, n = self.n_samples, self.n
        H = self.H.reshape(N, n, N, n)
        return np.stack([H[j, :, j, :] for j in range(N)])


class LTVLifted:
    """H and G_q of a learner's channel as operators on the LTV model of one trial.

    ε_j = w_q δq_j + w_dq δdq_j + w_ddq δddq_j, shifted by the lead, where δq, δdq are rows of
    δx and δddq_j = ddq_x[j] δx_j + ddq_v[j] δv_j; each product costs O(N) time and memory.
    """

    def __init__(self, model: TrialModel, weights: np.ndarray, lead: int):
        self.model, self.lead = model, int(lead)
        N, nx = model.n_samples, model.Phi.shape[1]
        self.n = n = model.C.shape[0]
        w_q, w_dq, w_ddq = weights
        out = np.zeros((N, n, nx))
        out[:, :, :n] += w_q * np.eye(n)
        out[:, :, n:2 * n] += w_dq * np.eye(n)
        self.C_eps = out + w_ddq * model.ddq_x          # (N, n, nx)
        self.D_eps = w_ddq * model.ddq_v                # (N, n, n)

    @property
    def n_samples(self) -> int:
        return self.model.n_samples

    @property
    def size(self) -> int:
        return self.n_samples * self.n

    def _unshift(self, y: np.ndarray) -> np.ndarray:
        """Transpose of the lead shift (N, n)."""
        if self.lead == 0:
            return y
        out = np.zeros_like(y)
        out[self.lead:] = y[:-self.lead]
        return out

    def H_mv(self, x: np.ndarray) -> np.ndarray:
        dv = x.reshape(-1, self.n)
        dx = self.model.state_change(dv)
        eps = np.einsum("jab,jb->ja", self.C_eps, dx) + np.einsum("jab,jb->ja", self.D_eps, dv)
        return shift_lead(eps, self.lead).ravel()

    def H_rmv(self, y: np.ndarray) -> np.ndarray:
        w = self._unshift(y.reshape(-1, self.n))
        return (self.model.output_adjoint(self.C_eps, w) + np.einsum("jba,jb->ja", self.D_eps, w)).ravel()

    def Gq_mv(self, x: np.ndarray) -> np.ndarray:
        return self.model.apply(x.reshape(-1, self.n)).ravel()

    def is_causal(self, tol: float = 0.0) -> bool:
        """δx_j depends on v_0 … v_{j−1} only, so H is block lower triangular unless a lead shifts it."""
        return self.lead == 0

    def diagonal_blocks(self) -> np.ndarray:
        """H_jj = w_ddq ∂ddq_j/∂v_j (lead 0); shape (N, n, n)."""
        return self.D_eps.copy()


def nominal_trial_ltv(loop: ClosedLoop, x0: np.ndarray, v: np.ndarray) -> TrialModel:
    """The LTV model of the trial of ``loop`` from ``x0`` under ``v`` (N·m, (N, n)), for an analysis:
    a trial that leaves the admissible set is a :class:`DivergenceError` of trial 1."""
    try:
        return linearize_trial(loop, x0, v)
    except LearnerError as exc:
        raise DivergenceError(1, float(loop.grid.t[-1]), str(exc)) from None


def lifted_model(loop: ClosedLoop, learner: HigherOrderILC, x0: np.ndarray, v: np.ndarray) -> LTVLifted:
    """The learner's lifted channel along the trial of ``loop`` from ``x0`` under ``v`` (N·m, (N, n))."""
    return LTVLifted(nominal_trial_ltv(loop, x0, v), learner.error.weights, learner.lead)


class OneTrialMaps:
    """The maps M_i = 𝒬(A_i − B_i H) of the input-error recursion, applied without forming them.

    ``apply(i, x)`` computes M_i x and ``apply_t(i, y)`` computes M_iᵀ y, for lifted vectors of
    length N·n (time-major).
    """

    def __init__(self, learner: HigherOrderILC, model: LiftedModel | LTVLifted):
        self.learner, self.model = learner, model

    def _q(self, x: np.ndarray, transpose: bool = False) -> np.ndarray:
        """𝒬 x by the learner's own filter, 𝒬ᵀ x by its adjoint (both O(N); the edges make 𝒬 non-symmetric)."""
        q_filter = self.learner.q_filter
        if q_filter is None:
            return x
        X = x.reshape(-1, self.model.n)
        return (q_filter.adjoint(X) if transpose else q_filter(X)).ravel()

    def _diag(self, gains: np.ndarray, x: np.ndarray) -> np.ndarray:
        return (x.reshape(-1, self.model.n) * gains).ravel()

    def apply(self, i: int, x: np.ndarray) -> np.ndarray:
        A, B = self.learner.A[i], self.learner.B[i]
        return self._q(self._diag(A, x) - self._diag(B, self.model.H_mv(x)))

    def apply_t(self, i: int, y: np.ndarray) -> np.ndarray:
        A, B = self.learner.A[i], self.learner.B[i]
        z = self._q(y, transpose=True)
        return self._diag(A, z) - self.model.H_rmv(self._diag(B, z))

    def is_causal(self, tol: float = 0.0) -> bool:
        """True when every M_i is block lower triangular in time (no Q-filter, H causal)."""
        return self.learner.q_filter is None and self.model.is_causal(tol)

    def diagonal_blocks(self) -> np.ndarray:
        """H_jj, the n × n diagonal time blocks of H; shape (N, n, n)."""
        return self.model.diagonal_blocks()

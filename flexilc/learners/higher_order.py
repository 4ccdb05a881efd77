"""The p-th order learning law of eq. 7.

.. math::

    v_{k+1}(t) = \\mathcal{Q}\\Big[\\sum_{i=1}^{p} A_i\\, v_{k+1-i}(t)
                 + \\sum_{i=1}^{p} B_i\\, \\varepsilon_{k+1-i}(t + \\lambda\\,dt)\\Big]

with diagonal gains A_i, B_i (eq. 7), the learning error ε a weighted sum of the
position, velocity and acceleration errors (the paper's example uses ε = e_ddq), an
optional zero-phase low-pass Q-filter 𝒬 and an optional lead of λ samples. With p = 1,
A = 1 it is the classic first-order law. History before the first trial counts as zero.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from flexilc.errors import ConfigError
from flexilc.jit import njit_cached
from flexilc.learners.limits import CLIP, DRIVE, check_constraints
from flexilc.learners.q_filter import ZeroPhaseLowPass


@dataclass(frozen=True)
class ErrorSignal:
    """ε = w_q e_q + w_dq e_dq + w_ddq e_ddq, the error channel a learner uses.

    The unit of ε is that of the signal with weight 1 (the weights carry the rest): rad/s² for
    the paper's acceleration error (``third_order``, ``first_order``: w_ddq = 1, eq. 7), rad for the
    position-based ``pd_q_*`` laws (w_q = 1, w_dq in s).

    Parameters
    ----------
    w_q : float
        Weight on e_q = q_d − q (rad).
    w_dq : float
        Weight on e_dq = dq_d − dq (rad/s).
    w_ddq : float
        Weight on e_ddq = ddq_d − ddq (rad/s²).
    """

    w_q: float = 0.0
    w_dq: float = 0.0
    w_ddq: float = 1.0

    def __post_init__(self):
        w = self.weights
        if not np.all(np.isfinite(w)) or not np.any(w != 0):
            raise ConfigError(f"learner.error weights must be finite and not all zero, got {w.tolist()}")

    @property
    def weights(self) -> np.ndarray:
        """(w_q, w_dq, w_ddq), shape (3,)."""
        return np.array([self.w_q, self.w_dq, self.w_ddq], dtype=float)

    def __call__(self, errors: np.ndarray) -> np.ndarray:
        """Combine ``errors`` of shape (3, N, n) (e_q, e_dq, e_ddq) into ε of shape (N, n)."""
        return np.tensordot(self.weights, errors, axes=1)


def shift_lead(x: np.ndarray, lead: int) -> np.ndarray:
    """x(t + lead·dt) along axis 0, zero beyond the horizon; shape preserved."""
    if lead == 0:
        return x
    out = np.zeros_like(x)
    out[:-lead] = x[lead:]
    return out


@njit_cached()
def _add_term(v_next, a, v, b, eps):  # pragma: no cover - compiled
    """v_next += a·v + b·ε in place, one sample and joint at a time (NumPy's ``v_next += a * v + b * eps``
    without its three temporaries); ``a``, ``b`` (n,), the rest (N, n)."""
    for k in range(v.shape[0]):
        for j in range(v.shape[1]):
            v_next[k, j] += a[j] * v[k, j] + b[j] * eps[k, j]


@dataclass(frozen=True)
class HigherOrderILC:
    """p-th order ILC law, eq. 7.

    Parameters
    ----------
    A : ndarray, shape (p, n)
        Diagonals of A_1 … A_p, dimensionless; row i weighs v_{k+1−i}.
    B : ndarray, shape (p, n)
        Diagonals of B_1 … B_p, N·m per unit of ε; row i weighs ε_{k+1−i}.
    error : ErrorSignal
        The learning error channel.
    q_filter : ZeroPhaseLowPass or None
        Optional zero-phase low-pass on the update.
    lead : int
        Time shift of ε in samples (≥ 0).
    constraints : str
        ``auto``/``on``: under torque limits the driver clips v (:data:`flexilc.learners.limits.CLIP`);
        ``off``: the drive alone saturates (:data:`~flexilc.learners.limits.DRIVE`).
    """

    A: np.ndarray
    B: np.ndarray
    error: ErrorSignal
    q_filter: ZeroPhaseLowPass | None = None
    lead: int = 0
    constraints: str = "auto"

    def __post_init__(self):
        A, B = np.atleast_2d(np.asarray(self.A, float)), np.atleast_2d(np.asarray(self.B, float))
        if A.shape != B.shape:
            raise ConfigError(f"learner: A and B must have the same shape (order × joints), got {A.shape} and {B.shape}")
        if not (np.all(np.isfinite(A)) and np.all(np.isfinite(B))):
            raise ConfigError("learner: A and B must be finite")
        check_constraints(self.constraints)
        if self.lead < 0:
            raise ConfigError(f"learner.lead must be ≥ 0 samples, got {self.lead}")
        object.__setattr__(self, "A", A)
        object.__setattr__(self, "B", B)

    @property
    def limit_rule(self) -> str:
        """Who keeps the torque within the limits (:mod:`flexilc.learners.limits`): the driver's clip, or none (``off``)."""
        return DRIVE if self.constraints == "off" else CLIP

    @property
    def order(self) -> int:
        """p, the number of past trials the law uses (eq. 7)."""
        return self.A.shape[0]

    @property
    def eq9_residual(self) -> np.ndarray:
        """ΣA_i − 1 per joint, shape (n,); eq. 9 asks for zero."""
        return self.A.sum(axis=0) - 1.0

    def learning_error(self, errors: np.ndarray) -> np.ndarray:
        """ε(t + lead·dt) from measured errors of shape (3, N, n); returns shape (N, n)."""
        return shift_lead(self.error(errors), self.lead)

    def next_input(self, past_inputs: Sequence[np.ndarray], past_errors: Sequence[np.ndarray]) -> np.ndarray:
        """v_{k+1} from the most recent trials (eq. 7).

        Parameters
        ----------
        past_inputs : sequence of ndarray, each (N, n)
            v_k, v_{k−1}, … most recent first, N·m. Fewer than p entries: the rest count as zero.
        past_errors : sequence of ndarray, each (3, N, n)
            Measured (e_q, e_dq, e_ddq) of the same trials, most recent first.

        Returns
        -------
        ndarray, shape (N, n)
            The learning input of the next trial, N·m.
        """
        return self.update(past_inputs[: self.order], [self.learning_error(e) for e in past_errors[: self.order]])

    def update(self, past_inputs: Sequence[np.ndarray], past_eps: Sequence[np.ndarray]) -> np.ndarray:
        """Eq. 7 on the learning error itself: v_{k+1} = 𝒬[Σ A_i v_{k+1−i} + Σ B_i ε_{k+1−i}].

        ``past_inputs`` and ``past_eps`` (each (N, n), most recent first) as in :meth:`next_input`,
        with ε already combined and shifted by the lead.
        """
        if len(past_inputs) != len(past_eps) or not past_inputs:
            raise ValueError("need the same positive number of past inputs and past errors")
        v_next = np.zeros(np.shape(past_inputs[0]))
        for i, (v_i, eps_i) in enumerate(zip(past_inputs[: self.order], past_eps[: self.order], strict=True)):
            _add_term(v_next, self.A[i], np.asarray(v_i, dtype=float), self.B[i], np.asarray(eps_i, dtype=float))
        return self.q_filter(v_next) if self.q_filter is not None else v_next

"""Desired link trajectory q_d(t) of the paper's example (from its ref. [9]).

.. math::

    q_{d,i}(t) = q_{0,i} + a_i\\,(1 - \\cos \\omega t) \\quad (t \\le t_{end}), \\qquad
    q_{d,i}(t) = q_{f,i} \\quad (t > t_{end})

Velocity and acceleration are the analytic derivatives (zero after ``t_end``).
With the paper's numbers ω·t_end = 3.15 ≠ π, so the reference has small jumps at t_end
in position (about 1e-3 rad), velocity and acceleration; MODEL.md keeps them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from flexilc.errors import ConfigError
from flexilc.jit import njit_cached
from flexilc.reference.base import Reference


@njit_cached(inline="always", error_model="numpy")
def evaluate(p, t, qd, dqd, ddqd):
    """Write q_d(t), dq_d(t), ddq_d(t) into ``qd``, ``dqd``, ``ddqd`` (each shape (n,))."""
    n = qd.shape[0]
    omega, t_end = p[0], p[1]
    if t <= t_end:
        c, s = np.cos(omega * t), np.sin(omega * t)
        for i in range(n):
            a = p[2 + n + i]
            qd[i] = p[2 + i] + a * (1.0 - c)
            dqd[i] = a * omega * s
            ddqd[i] = a * omega * omega * c
    else:
        for i in range(n):
            qd[i] = p[2 + 2 * n + i]
            dqd[i] = 0.0
            ddqd[i] = 0.0


@dataclass(frozen=True)
class CosineReference(Reference):
    """One-minus-cosine move followed by a hold.

    Parameters
    ----------
    q0 : tuple of float
        Start angles q_d(0), rad, shape (n,).
    amplitude : tuple of float or None
        a_i, rad, shape (n,); None makes the move end at ``q_final``: a = (q_final − q0) / (1 − cos ω t_end).
    omega : float
        ω, rad/s (> 0).
    t_end : float
        End of the move, s (> 0).
    q_final : tuple of float
        Hold angles for t > t_end, rad, shape (n,).
    """

    q0: tuple = (-1.57, 2.967)
    amplitude: tuple = (0.916, -1.047)
    omega: float = 1.26
    t_end: float = 2.5
    q_final: tuple = (0.261, 0.8726)

    #: Compiled q_d(t), bound into the RK4 kernels by :func:`flexilc.sim.kernel.compiled_for`.
    evaluate = staticmethod(evaluate)

    def __post_init__(self):
        if self.amplitude is None:
            reach = 1.0 - np.cos(self.omega * self.t_end)
            if not abs(reach) > 1e-9:
                raise ConfigError(f"reference: amplitude null needs cos(omega·t_end) ≠ 1, got omega = {self.omega}, "
                                  f"t_end = {self.t_end}")
            object.__setattr__(self, "amplitude", tuple((np.asarray(self.q_final, float) - np.asarray(self.q0, float)) / reach))
        for name in ("q0", "amplitude", "q_final"):
            object.__setattr__(self, name, tuple(float(x) for x in getattr(self, name)))
        n = len(self.q0)
        if len(self.amplitude) != n or len(self.q_final) != n:
            raise ConfigError(f"reference: q0, amplitude and q_final need the same length, got "
                              f"{len(self.q0)}, {len(self.amplitude)}, {len(self.q_final)}")
        if not self.omega > 0:
            raise ConfigError(f"reference.omega must be > 0, got {self.omega}")
        if not self.t_end > 0:
            raise ConfigError(f"reference.t_end must be > 0, got {self.t_end}")

    @property
    def n_joints(self) -> int:
        return len(self.q0)

    def kernel_params(self) -> np.ndarray:
        """Packed for :func:`evaluate`: (omega, t_end, q0…, amplitude…, q_final…), shape (2 + 3n,)."""
        return np.array([self.omega, self.t_end, *self.q0, *self.amplitude, *self.q_final], dtype=np.float64)

"""A piecewise-polynomial reference: the one mechanism behind ``reference.kind`` septic, table and waypoints.

On the breakpoints x_0 < x_1 < … < x_m (s), shared by the joints, joint i follows on [x_k, x_{k+1})

.. math::

    q_{d,i}(t) = \\sum_{r=0}^{d} c_{k,i,r}\\,(t - x_k)^{d-r}

(highest power first, as :class:`scipy.interpolate.PPoly`), and dq_d, ddq_d are the analytic derivatives,
all three evaluated by one Horner pass. Before x_0 it holds q_d(x_0), from x_m on it holds q_d(x_m), both at
rest (dq_d = ddq_d = 0): a move is as smooth there as it is at rest at its ends. The compiled
:func:`evaluate` (degree ≤ 7) finds the interval by a uniform-grid guess (exact for a table sampled at a constant rate),
up to four steps to a neighbour (a spline's not-a-knot ends shift its knots by two), and a binary search
when that misses too (uneven breaks).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from flexilc.errors import ConfigError
from flexilc.jit import njit_cached
from flexilc.reference.base import Reference

#: Coefficients per polynomial in the kernel: degree ≤ 7 (a septic), lower degrees padded with leading zeros.
#: A constant, so that numba unrolls the Horner loop (a loop over a runtime degree costs twice the time).
ORDER = 8


@njit_cached(inline="always", error_model="numpy")
def evaluate(p, t, qd, dqd, ddqd):
    """Write q_d(t), dq_d(t), ddq_d(t) (rad, rad/s, rad/s²; each shape (n,)) of the packed polynomials
    ``p`` = (m, m / (x_m − x_0), x_0 … x_m, c) with c of shape (m, n, 8) flattened (see
    :meth:`PiecewisePolynomial.kernel_params`)."""
    n = qd.shape[0]
    m = np.int64(p[0])  # np.int64 and if, not int() and min(): inlined in the kernel those cost ~60 ns a call
    x0, xm = p[2], p[2 + m]
    held = t < x0 or t >= xm
    if t < x0:
        k, s = 0, 0.0
    elif t >= xm:
        k, s = m - 1, xm - p[1 + m]
    else:
        k = np.int64((t - x0) * p[1])  # exact on uniform breaks
        if k > m - 1:
            k = m - 1
        for _ in range(4):
            if t < p[2 + k]:
                k -= 1
            elif t >= p[3 + k]:
                k += 1
            else:
                break
        if not (p[2 + k] <= t < p[3 + k]):
            lo, hi = 0, m
            while hi - lo > 1:
                mid = (lo + hi) // 2
                if p[2 + mid] <= t:
                    lo = mid
                else:
                    hi = mid
            k = lo
        s = t - p[2 + k]
    base = 3 + m + k * n * ORDER
    for i in range(n):
        c = base + i * ORDER
        q, dq, ddq = p[c], 0.0, 0.0
        for r in range(1, ORDER):
            ddq = ddq * s + dq
            dq = dq * s + q
            q = q * s + p[c + r]
        qd[i] = q
        dqd[i] = 0.0 if held else dq
        ddqd[i] = 0.0 if held else 2.0 * ddq


@dataclass(frozen=True, eq=False)
class PiecewisePolynomial(Reference):
    """Polynomials of degree d per joint between shared breakpoints, held at rest outside them.

    Parameters
    ----------
    breaks : ndarray
        x_0 < … < x_m, s, shape (m + 1,); the move ends at ``t_end`` = x_m.
    coeffs : ndarray
        c_{k,r,i}: interval k, power d − r of (t − x_k), joint i; shape (m, d + 1, n) (rad/s^(d−r)), d ≤ 7.
    """

    breaks: np.ndarray
    coeffs: np.ndarray

    #: Compiled q_d(t), bound into the RK4 kernels by :func:`flexilc.sim.kernel.compiled_for`.
    evaluate = staticmethod(evaluate)

    def __post_init__(self):
        breaks = np.ascontiguousarray(self.breaks, dtype=np.float64)
        coeffs = np.ascontiguousarray(self.coeffs, dtype=np.float64)
        if (breaks.ndim != 1 or coeffs.ndim != 3 or coeffs.shape[0] != breaks.size - 1 or breaks.size < 2
                or not 1 <= coeffs.shape[1] <= ORDER):
            raise ConfigError(f"reference: a piecewise polynomial needs m + 1 ≥ 2 breakpoints and (m, d + 1, n) "
                              f"coefficients, d ≤ {ORDER - 1}, got {breaks.shape} and {coeffs.shape}")
        if not np.all(np.diff(breaks) > 0) or not np.all(np.isfinite(coeffs)):
            raise ConfigError("reference: the breakpoints must increase and the coefficients be finite")
        object.__setattr__(self, "breaks", breaks)
        object.__setattr__(self, "coeffs", coeffs)

    @property
    def n_joints(self) -> int:
        return self.coeffs.shape[2]

    @property
    def t_end(self) -> float:
        """End of the move, s: the last breakpoint."""
        return float(self.breaks[-1])

    def kernel_params(self) -> np.ndarray:
        """Packed for :func:`evaluate`: (m, m / (x_m − x_0), x_0 … x_m, c as (m, n, 8) in C order, each polynomial
        padded to degree 7 with leading zeros), shape (3 + m + 8 m n,)."""
        m, order, n = self.coeffs.shape
        padded = np.concatenate([np.zeros((m, ORDER - order, n)), self.coeffs], axis=1)
        return np.concatenate([[m, m / (self.breaks[-1] - self.breaks[0])], self.breaks, padded.transpose(0, 2, 1).ravel()])


def from_derivatives(breaks: np.ndarray, derivatives: np.ndarray) -> PiecewisePolynomial:
    """The piecewise polynomial whose interval k has, at its left end x_k, the derivatives ``derivatives[k]``.

    Parameters
    ----------
    breaks : ndarray
        x_0 < … < x_m, s, shape (m + 1,).
    derivatives : ndarray
        q^(r)(x_k⁺) for r = 0 … d, shape (m, d + 1, n) (rad/s^r); the Taylor coefficients at x_k are these
        divided by r!.
    """
    d = derivatives.shape[1] - 1
    factorial = np.cumprod([1.0, *range(1, d + 1)])
    return PiecewisePolynomial(breaks, (derivatives / factorial[None, :, None])[:, ::-1, :])

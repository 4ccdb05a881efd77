"""Frequency-domain convergence map of a learner on the plant linearised at configurations.

For the closed loop linearised at rest at q* (:mod:`flexilc.analysis.linearize`), the
learner's channel responds to v as H(jω) = e^{jω·lead·dt} (w_q + w_dq jω + w_ddq (jω)²) G_q(jω).
The per-frequency recursion of eq. 7 has coefficients a_i(ω) = Q(ω)(A_i − B_i H(jω)), with a
zero-phase (forward–backward) Q counted as |Q|² = :meth:`ZeroPhaseLowPass.gain`.
The convergence factor is the largest root modulus of det(w^p I − Σ a_i(ω) w^{p−i}) = 0, i.e.
the spectral radius of the block companion of the a_i(ω); for p = 1 and one joint it is
|Q(1 − L G)|.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from scipy.optimize import brentq, minimize_scalar

from flexilc.analysis.convergence import recursion_blocks, small_companion
from flexilc.analysis.linearize import linearize_at_rest, link_response
from flexilc.learners import HigherOrderILC
from flexilc.sim import ClosedLoop


def channel_response(learner: HigherOrderILC, G_q: np.ndarray, omega: np.ndarray, dt: float) -> np.ndarray:
    """H(jω) of the learner's channel from G_q(jω) (shape (W, n, n)); same shape."""
    w_q, w_dq, w_ddq = learner.error.weights
    s = 1j * omega
    scale = np.exp(s * learner.lead * dt) * (w_q + w_dq * s + w_ddq * s**2)
    return scale[:, None, None] * G_q


def q_gain(learner: HigherOrderILC, omega: np.ndarray) -> np.ndarray:
    """|Q| as it acts on the update at ω (rad/s): |Q_one_pass|² for the zero-phase filter, else 1."""
    return np.ones_like(omega) if learner.q_filter is None else learner.q_filter.gain(omega)


def convergence_factor(learner: HigherOrderILC, H: np.ndarray, Q: np.ndarray) -> np.ndarray:
    """Largest root modulus of the per-frequency recursion; H (W, n, n), Q (W,) -> (W,)."""
    out = np.empty(len(Q))
    for k in range(len(Q)):
        out[k] = np.abs(np.linalg.eigvals(small_companion(recursion_blocks(learner, H[k], Q[k])))).max()
    return out


def transient_growth(learner: HigherOrderILC, H: np.ndarray, Q: np.ndarray, trials: int) -> float:
    """max over ω and k ≤ K of ‖𝒜(ω)^k‖₂ restricted to the input rows (top block row)."""
    worst = 0.0
    n = H.shape[1]
    for k in range(len(Q)):
        C = small_companion(recursion_blocks(learner, H[k], Q[k]))
        P = np.eye(C.shape[0], dtype=C.dtype)
        for _ in range(trials):
            P = C @ P
            worst = max(worst, float(np.linalg.norm(P[:n], 2)))
    return worst


def unstable_bands(omega: np.ndarray, factor: np.ndarray,
                   factor_at: Callable[[float], float] | None = None) -> list[tuple[float, float]]:
    """Contiguous frequency intervals (rad/s) where the factor is ≥ 1.

    With ``factor_at`` (the factor at one frequency), each edge that lies between two grid
    points is refined to the crossing of 1 by Brent's method; edges at the ends of the grid stay.
    """
    bad = factor >= 1.0

    def edge(k_out: int, k_in: int) -> float:
        if factor_at is None:
            return float(omega[k_in])
        return float(brentq(lambda w: factor_at(w) - 1.0, omega[min(k_out, k_in)], omega[max(k_out, k_in)],
                            xtol=1e-9, rtol=1e-12))

    bands, start = [], None
    for k, b in enumerate(bad):
        if b and start is None:
            start = k
        if start is not None and (not b or k == len(bad) - 1):
            stop = k if b else k - 1
            lo = edge(start - 1, start) if start > 0 else float(omega[start])
            hi = edge(stop + 1, stop) if stop < len(bad) - 1 else float(omega[stop])
            bands.append((lo, hi))
            start = None
    return bands


def refined_peak(omega: np.ndarray, factor: np.ndarray, factor_at: Callable[[float], float]) -> tuple[float, float]:
    """(ω, factor) of the largest factor, refined between the grid neighbours of the grid maximum."""
    k = int(np.argmax(factor))
    lo, hi = np.log(omega[max(k - 1, 0)]), np.log(omega[min(k + 1, len(omega) - 1)])
    if hi <= lo:
        return float(omega[k]), float(factor[k])
    res = minimize_scalar(lambda x: -factor_at(np.exp(x)), bounds=(lo, hi), method="bounded",
                          options={"xatol": 1e-10})
    w, f = float(np.exp(res.x)), float(-res.fun)
    return (w, f) if f >= factor[k] else (float(omega[k]), float(factor[k]))


def reference_energy_band(loop: ClosedLoop, fraction: float = 0.99) -> float:
    """ω (rad/s) below which ``fraction`` of the reference velocity's energy lies."""
    t = loop.grid.t
    dqd = loop.reference.sample(t)[1]
    spec = (np.abs(np.fft.rfft(dqd, axis=0)) ** 2).sum(axis=1)
    omega = 2 * np.pi * np.fft.rfftfreq(len(t), loop.grid.dt)
    cum = np.cumsum(spec) / spec.sum()
    return float(omega[np.searchsorted(cum, fraction)])


def frequency_map(loop: ClosedLoop, learner: HigherOrderILC, configurations: dict[str, np.ndarray],
                  omega: np.ndarray, trials: int) -> dict:
    """Convergence factor per frequency at each configuration.

    Returns, per configuration name, ``q`` (rad), ``factor`` (W,), ``max`` and ``omega_at_max``
    (refined between grid points), ``bands`` (where ≥ 1, edges refined to the crossing of 1) and
    ``transient_growth`` (on every 8th frequency, to keep it quick).
    """
    Q = q_gain(learner, omega)
    out = {}
    for name, q_star in configurations.items():
        A, B = linearize_at_rest(loop, q_star)

        def response(w: np.ndarray, A=A, B=B) -> tuple[np.ndarray, np.ndarray]:
            """(H(jω), convergence factor) at the frequencies ``w`` (rad/s)."""
            Hw = channel_response(learner, link_response(A, B, w), w, loop.grid.dt)
            return Hw, convergence_factor(learner, Hw, q_gain(learner, w))

        def factor_at(w: float, response=response) -> float:
            return float(response(np.atleast_1d(float(w)))[1][0])

        H, factor = response(omega)

        w_max, f_max = refined_peak(omega, factor, factor_at)
        out[name] = {
            "q": np.asarray(q_star).tolist(), "factor": factor, "max": f_max, "omega_at_max": w_max,
            "bands": unstable_bands(omega, factor, factor_at),
            "transient_growth": transient_growth(learner, H[::8], Q[::8], trials)}
    return out

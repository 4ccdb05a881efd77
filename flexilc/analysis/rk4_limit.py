"""The largest RK4 step that keeps a closed loop's decaying modes decaying.

One RK4 step multiplies a mode e^{λt} by R(hλ) = 1 + z + z²/2 + z³/6 + z⁴/24 (z = hλ). A
decaying mode (Re λ < 0) stays decaying while |R(hλ)| ≤ 1; past that step the simulation grows
without bound although the loop is stable (the run then "diverges" in trial 1). Growing modes
(an unstable loop, e.g. ``feedback=paper_literal``) grow at any step and are left out.
"""

from __future__ import annotations

import numpy as np

from flexilc.analysis.linearize import linearize_at_rest
from flexilc.sim import ClosedLoop


def rk4_gain(z: np.ndarray) -> np.ndarray:
    """|R(z)|, the factor by which one RK4 step scales the mode z = h·λ (complex, any shape)."""
    return np.abs(1 + z + z ** 2 / 2 + z ** 3 / 6 + z ** 4 / 24)


def step_limit(eigenvalues: np.ndarray, points: int = 400) -> float:
    """The largest step h, s, with |R(h·λ)| ≤ 1 for every decaying mode λ (1/s) and every smaller h.

    ``inf`` when no mode decays. Found on a grid of ``points`` steps up to 3.2/max|λ| (the stable
    region of RK4 reaches |z| = 2.96 in the left half-plane), then refined by bisection.
    """
    lam = np.asarray(eigenvalues)[np.real(eigenvalues) < 0]
    if lam.size == 0:
        return np.inf
    h = np.linspace(0.0, 3.2 / np.abs(lam).max(), points)
    unstable = (rk4_gain(np.outer(h, lam)) > 1 + 1e-12).any(axis=1)
    lo, hi = h[np.argmax(unstable) - 1], h[np.argmax(unstable)]
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if not (rk4_gain(mid * lam) > 1 + 1e-12).any() else (lo, mid)
    return float(lo)


def loop_step_limit(loop: ClosedLoop, poses: int = 8) -> tuple[float, float]:
    """(largest stable RK4 step, s; fastest decaying mode |λ|, rad/s) of ``loop`` linearised at rest at
    ``poses`` points of q_d(t) evenly spread over the trial (the modes change with the pose: on the
    paper's arm the limit is 0.0475 s at the start pose and 0.0326 s along the move)."""
    qd = loop.reference.sample(np.linspace(0.0, loop.grid.T, poses))[0]
    lam = np.concatenate([np.linalg.eigvals(linearize_at_rest(loop, q)[0]) for q in qd])
    decaying = lam[np.real(lam) < 0]
    return step_limit(lam), float(np.abs(decaying).max()) if decaying.size else 0.0

"""Rest-to-rest septic moves: ``reference.kind=septic`` (one move) and ``reference.kind=waypoints`` (one per leg).

A move from q_a to q_b in T seconds follows

.. math::

    q_d(t) = q_a + (q_b - q_a)\\, s(\\tau), \\quad s(\\tau) = 35\\tau^4 - 84\\tau^5 + 70\\tau^6 - 20\\tau^7,
    \\quad \\tau = t / T \\in [0, 1],

the lowest-degree polynomial with s(0) = 0, s(1) = 1 and its first three derivatives zero at both ends: the
move starts and ends at rest with no step in acceleration or jerk, so q_d is C³, what an elastic arm needs
(u → q has relative degree 4: a step in the jerk of q_d asks for a step in the motor's torque rate, a kink
in q_d for an impulse). Its peaks scale as |q^(r)| ≤ S_r |q_b − q_a| / T^r with S_r = max |s^(r)|
(:data:`PEAKS`: 35/16 = 2.1875, 7.5132, 52.5), which gives each leg of a waypoint list its shortest
duration within the limits (:func:`waypoints`).

Why rest-to-rest septic legs and not a library: ``ruckig`` plans jerk-limited, time-optimal motions, whose
jerk steps make them only C² (the arm's motor torque would have to jump); minimum-snap polynomials through
the waypoints do not stop at them but meet velocity, acceleration and jerk limits only by iterating on the
leg times, with no bound between the samples. The septic legs meet every limit by construction (the peak
of each derivative is known in closed form), stop at each waypoint (what a pick-and-place task does) and
cost one closed-form duration per leg; the price is speed: no leg runs through a waypoint.
"""

from __future__ import annotations

import numpy as np

from flexilc.errors import ConfigError
from flexilc.reference.piecewise import PiecewisePolynomial

#: s(τ) = 35τ⁴ − 84τ⁵ + 70τ⁶ − 20τ⁷ by power of τ, lowest first.
SHAPE = np.polynomial.Polynomial([0, 0, 0, 0, 35, -84, 70, -20])


def _peak(order: int) -> float:
    """max |s^(order)(τ)| over τ ∈ [0, 1]: at an end or a root of the next derivative."""
    d = SHAPE.deriv(order)
    roots = d.deriv().roots()
    taus = np.r_[0.0, 1.0, roots[(np.abs(roots.imag) < 1e-12) & (roots.real >= 0) & (roots.real <= 1)].real]
    return float(np.max(np.abs(d(taus))))


#: Peaks S_1, S_2, S_3 of |s'|, |s''|, |s'''| on [0, 1] (35/16, 7.5132, 52.5).
PEAKS = tuple(_peak(r) for r in (1, 2, 3))


def _legs(poses: np.ndarray, durations: np.ndarray, dwell: float) -> PiecewisePolynomial:
    """Septic legs from pose k to pose k + 1 (``poses`` shape (K, n), rad) lasting ``durations[k]`` (s),
    each followed but the last by a hold of ``dwell`` s, from t = 0."""
    n = poses.shape[1]
    coeffs, breaks = [], [0.0]
    for k, (a, b, T) in enumerate(zip(poses[:-1], poses[1:], durations, strict=True)):
        leg = np.zeros((8, n))
        leg[:4] = (b - a)[None, :] * (SHAPE.coef[:3:-1] / T ** np.arange(7, 3, -1))[:, None]
        leg[7] = a
        coeffs.append(leg)
        breaks.append(breaks[-1] + T)
        if dwell > 0 and k < len(durations) - 1:
            hold = np.zeros((8, n))
            hold[7] = b
            coeffs.append(hold)
            breaks.append(breaks[-1] + dwell)
    return PiecewisePolynomial(np.array(breaks), np.array(coeffs))


def septic(q0: list[float], q_final: list[float], t_end: float) -> PiecewisePolynomial:
    """The rest-to-rest septic move from ``q0`` to ``q_final`` (rad, shape (n,)) in ``t_end`` (s), held after.

    Raises
    ------
    ConfigError
        For q0 and q_final of different lengths or t_end ≤ 0.
    """
    if len(q0) != len(q_final):
        raise ConfigError(f"reference: q0 and q_final need the same length, got {len(q0)} and {len(q_final)}")
    if not t_end > 0:
        raise ConfigError(f"reference.t_end must be > 0, got {t_end}")
    return _legs(np.array([q0, q_final], dtype=float), np.array([float(t_end)]), 0.0)


def _limit(name: str, value: list[float], n: int) -> np.ndarray:
    """A per-joint limit (one number for every joint or one per joint), each > 0."""
    limit = np.asarray(value if value is not None else [], dtype=float).ravel()
    if limit.size == 1:
        limit = np.full(n, limit[0])
    if limit.size != n:
        raise ConfigError(f"reference.{name} must be one number or {n} numbers (one per joint), got {value}")
    bad = np.flatnonzero(~(limit > 0) | ~np.isfinite(limit))
    if bad.size:
        raise ConfigError(f"reference.{name}, joint {bad[0] + 1}: {limit[bad[0]]:g} is not a limit > 0")
    return limit


def leg_durations(poses: np.ndarray, v_max: np.ndarray, a_max: np.ndarray, j_max: np.ndarray) -> np.ndarray:
    """The shortest duration of each septic leg (s, shape (K − 1,)) that keeps every joint within its limits:
    T_k = max over joints i and orders r of (S_r |Δq_{k,i}| / L_{r,i})^(1/r), L = (v_max, a_max, j_max)."""
    step = np.abs(np.diff(poses, axis=0))
    times = [(S * step / L) ** (1.0 / r) for r, S, L in zip((1, 2, 3), PEAKS, (v_max, a_max, j_max), strict=True)]
    return np.max(np.stack(times), axis=(0, 2))


def waypoints(waypoints: list[list[float]], v_max: list[float], a_max: list[float], j_max: list[float],
              dwell: float, n: int, T: float) -> PiecewisePolynomial:
    """Rest-to-rest septic legs through the joint ``waypoints``, each as short as the limits allow.

    Parameters
    ----------
    waypoints : list of list of float
        K ≥ 2 poses, rad, each of n angles; the first is q_d(0).
    v_max, a_max, j_max : list of float
        Velocity (rad/s), acceleration (rad/s²) and jerk (rad/s³) limits, one number for every joint or
        one per joint, each > 0.
    dwell : float
        Hold at each intermediate waypoint, s (≥ 0).
    n : int
        Joints of the arm.
    T : float
        The trial's horizon ``sim.T``, s: the motion must end within it.

    Raises
    ------
    ConfigError
        For fewer than two waypoints, a pose that is not n finite numbers, two equal consecutive poses, a limit
        that is not > 0, a negative dwell, or a motion that needs longer than T.
    """
    if waypoints is None or len(waypoints) < 2:
        raise ConfigError(f"reference.waypoints needs at least 2 poses (start and goal), got "
                          f"{0 if waypoints is None else len(waypoints)}")
    for k, pose in enumerate(waypoints):
        if not isinstance(pose, (list, tuple)) or len(pose) != n:
            raise ConfigError(f"reference.waypoints[{k}] must be a pose of {n} angles (rad), one per joint, got {pose}")
        if not all(isinstance(a, (int, float)) and not isinstance(a, bool) and np.isfinite(a) for a in pose):
            raise ConfigError(f"reference.waypoints[{k}] must hold finite numbers (rad), got {pose}")
    poses = np.array(waypoints, dtype=float)
    limits = [_limit(name, value, n) for name, value in (("v_max", v_max), ("a_max", a_max), ("j_max", j_max))]
    if not dwell >= 0:
        raise ConfigError(f"reference.dwell must be ≥ 0 s, got {dwell}")
    durations = leg_durations(poses, *limits)
    same = np.flatnonzero(durations == 0)
    if same.size:
        raise ConfigError(f"reference.waypoints[{same[0]}] and [{same[0] + 1}] are the same pose "
                          "(use reference.dwell to hold at a waypoint)")
    reference = _legs(poses, durations, float(dwell))
    if reference.t_end > T:
        raise ConfigError(f"reference.waypoints: the motion takes {reference.t_end:.4g} s within the limits, beyond "
                          f"sim.T = {T:g} s (raise sim.T or the limits)")
    return reference

"""Feasibility of a reference under the drives' torque limits: the motor torque q_d needs on the nominal model.

Inverse dynamics of the elastic arm (MODEL.md, eq. 25) along q_d(t): the link equation gives the spring
torque, hence the rotor angle, and the rotor equation the motor torque,

.. math::

    \\tau = M(q_d)\\,\\ddot q_d + c(q_d, \\dot q_d) + g(q_d) + F_1 \\dot q_d = K(\\theta - q_d),\\qquad
    \\theta = q_d + K^{-1}\\tau,\\qquad
    u = J\\ddot\\theta + F_m\\dot\\theta + \\tau,

with :math:`\\dot\\theta = \\dot q_d + K^{-1}\\dot\\tau` and :math:`\\ddot\\theta = \\ddot q_d + K^{-1}\\ddot\\tau`.
u needs q_d's fourth derivative (u → q has relative degree 4); a reference gives q_d, dq_d, ddq_d, so
:math:`\\dot\\tau` and :math:`\\ddot\\tau` are differences of τ on the simulation grid: central, second order
(one-sided second order at the ends). Their error in u is about (dt²/12)·|τ⁽⁴⁾|·J/K + (dt²/6)·|τ⁽³⁾|·Fm/K:
below 1e-6 N·m for the paper's arm and move at dt = 1 ms (tested against the analytic one-joint arm).

Where q_d's acceleration jumps (the paper's move at t_end, whose ω·t_end is 3.15, not π) τ jumps, and
exact tracking needs an unbounded torque there whatever the limit: such a step is reported as a *jump*
(its time and the step of τ), and the samples whose differences straddle it are left out of the peak.
The arm starts at rest (MODEL.md), so a reference that starts moving (dq_d(0) or ddq_d(0) ≠ 0) jumps at t = 0.

:func:`feasibility` compares the rest with the limits u_max, per joint: the peak |u| needed, its time, by how
much it exceeds u_max and the fraction of the trial beyond it. Pure: no I/O.
"""

from __future__ import annotations

import numpy as np

#: What a plant needs for the inverse dynamics (the shipped arms have them; a plug-in arm may not).
NEEDS = ("mass_matrix", "bias", "gravity", "K", "J", "F1", "Fm")

#: A step of τ between two samples counts as a jump when it is this many times the steps on either side ...
JUMP_RATIO = 10.0
#: ... and more than this fraction of max|τ| (so a held reference's rounding noise is none).
JUMP_FLOOR = 1e-6


def derivatives(y: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """First and second time derivatives of samples ``y`` (N, …) at step ``dt`` (s), second-order differences
    (central inside, one-sided at both ends); N ≥ 4."""
    d1 = np.gradient(y, dt, axis=0, edge_order=2)
    d2 = np.empty_like(y)
    d2[1:-1] = (y[2:] - 2.0 * y[1:-1] + y[:-2]) / dt**2
    d2[0] = (2.0 * y[0] - 5.0 * y[1] + 4.0 * y[2] - y[3]) / dt**2
    d2[-1] = (2.0 * y[-1] - 5.0 * y[-2] + 4.0 * y[-3] - y[-4]) / dt**2
    return d1, d2


def link_torque(plant, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray) -> np.ndarray:
    """τ = M(q) ddq + c(q, dq) + g(q) + F1 dq along samples (N, n) of q (rad), dq, ddq; N·m, shape (N, n).
    All samples at once by the plant's ``rigid_torque`` where it has one (the paper's arm, the chains), else sample
    by sample from its ``mass_matrix`` and ``bias``."""
    if hasattr(plant, "rigid_torque"):
        tau = plant.rigid_torque(q, dq, ddq)
    else:
        tau = np.array([plant.mass_matrix(q[j]) @ ddq[j] + plant.bias(q[j], dq[j]) for j in range(len(q))])
    return tau + np.asarray(plant.F1) * dq


def needed_torque(plant, reference, t: np.ndarray) -> dict:
    """The motor torque that ``reference`` needs on ``plant`` at the grid times ``t`` (s, uniform, N ≥ 4).

    Returns
    -------
    dict
        ``u`` (N, n) N·m, the motor torque; ``theta`` (N, n) rad, the rotor angle; ``tau`` (N, n) N·m, the
        spring torque K(θ − q_d); ``smooth`` (N,) bool, the samples whose differences straddle no jump;
        ``jumps``, a list of (t, step of τ (n,) N·m): where q_d's acceleration jumps, t the sample before the
        step (t = 0 included when the reference does not start at rest, the step then from the rest state's
        τ = g(q_d(0))).
    """
    dt = float(t[1] - t[0])
    q, dq, ddq = reference.sample(t)
    K, J, Fm = (np.asarray(getattr(plant, name), dtype=float) for name in ("K", "J", "Fm"))
    tau = link_torque(plant, q, dq, ddq)
    dtau, ddtau = derivatives(tau, dt)
    theta = q + tau / K
    u = J * (ddq + ddtau / K) + Fm * (dq + dtau / K) + tau
    step = np.abs(np.diff(tau, axis=0)).max(axis=1)  # (N − 1,): the largest step of τ over the joints
    around = np.maximum(np.concatenate([[0.0], step[:-1]]), np.concatenate([step[1:], [0.0]]))
    floor = JUMP_FLOOR * max(1.0, float(np.abs(tau).max()))
    smooth = np.ones(len(t), dtype=bool)
    jumps = []
    start = tau[0] - plant.gravity(q[0])  # the arm starts at rest, where τ = g(q_d(0)) and dθ = 0
    if np.abs(start).max() > floor or np.abs(dq[0] + dtau[0] / K).max() * dt * np.abs(K).max() > floor:
        jumps.append((0.0, start))
    for j in np.flatnonzero((step > JUMP_RATIO * around) & (step > floor)):
        jumps.append((float(t[j]), tau[j + 1] - tau[j]))
        smooth[max(0, j - 2):j + 4] = False  # every difference stencil that reaches across samples j, j + 1
    return {"u": u, "theta": theta, "tau": tau, "smooth": smooth, "jumps": jumps}


def _finite(x: float) -> float | None:
    return float(x) if np.isfinite(x) else None


def feasibility(loop) -> dict:
    """Whether the reference of ``loop`` (a :class:`~flexilc.sim.trial.ClosedLoop`, the nominal one) is feasible
    under its drives' limits ``loop.u_max``: the report that run.json and analysis.json hold as ``feasibility``.

    Returns
    -------
    dict
        ``feasible`` (True, False, or None for a loop without limits), ``method``, ``jumps`` (``t`` s and
        ``delta_tau`` N·m per joint, where exact tracking needs unbounded torque), and per joint in ``joints``:
        ``joint`` (1-based), ``u_max`` (N·m or None), ``peak_u`` (N·m, the largest needed |u| off the jumps),
        ``t_peak`` (s), ``excess`` (peak_u − u_max, N·m, or None), ``frac_beyond`` (fraction of the smooth
        samples with |u| > u_max) and ``t_beyond`` ([first, last] time beyond, s, or None). For a plant
        without what the inverse dynamics needs (:data:`NEEDS`), ``feasible`` None, ``method`` saying which
        it lacks, and no jumps or joints: the check is left out, not the run.
    """
    lacks = [name for name in NEEDS if not hasattr(loop.plant, name)]
    if lacks:
        return {"feasible": None, "jumps": [], "joints": [],
                "method": f"not computed: the plant {type(loop.plant).__name__} has no {', '.join(lacks)} (inverse dynamics)"}
    t = loop.grid.t
    need = needed_torque(loop.plant, loop.reference, t)
    u, smooth = np.abs(need["u"]), need["smooth"]
    u_max = loop.u_max
    joints = []
    for i in range(loop.n_joints):
        ui = np.where(smooth, u[:, i], 0.0)
        k = int(np.argmax(ui))
        beyond = smooth & (u[:, i] > u_max[i])
        joints.append({"joint": i + 1, "u_max": _finite(u_max[i]), "peak_u": float(ui[k]), "t_peak": float(t[k]),
                       "excess": _finite(ui[k] - u_max[i]), "frac_beyond": float(beyond.sum() / smooth.sum()),
                       "t_beyond": [float(t[beyond][0]), float(t[beyond][-1])] if beyond.any() else None})
    return {"feasible": (not any(j["t_beyond"] for j in joints)) if loop.limited else None,
            "method": ("inverse dynamics of the nominal elastic arm along q_d: tau = M ddq_d + c + g + F1 dq_d, "
                       "theta = q_d + tau/K, u = J ddtheta + Fm dtheta + tau; dtau, ddtau by second-order "
                       f"differences on the grid (dt = {loop.grid.dt:g} s)"),
            "jumps": [{"t": tj, "delta_tau": np.asarray(d, dtype=float).tolist()} for tj, d in need["jumps"]],
            "joints": joints}


def warning(report: dict) -> str | None:
    """The one warning line of an infeasible ``report`` (:func:`feasibility`), or None when it is feasible or
    unlimited: per joint beyond its limit, the torque needed, where, by how much and for how long."""
    if report["feasible"] is not False:
        return None
    parts = [f"joint {j['joint']} needs {j['peak_u']:.4g} N·m at t = {j['t_peak']:.3g} s (u_max {j['u_max']:g} N·m, "
             f"{j['excess']:.3g} N·m over; beyond it {100 * j['frac_beyond']:.3g} % of the trial, "
             f"t = {j['t_beyond'][0]:.3g}–{j['t_beyond'][1]:.3g} s)" for j in report["joints"] if j["t_beyond"]]
    jumps = ", ".join(f"{jump['t']:g}" for jump in report["jumps"])
    also = f"; its acceleration also jumps at t = {jumps} s (no finite torque follows it exactly there)" if jumps else ""
    return (f"the reference is infeasible under plant.u_max on the nominal model: {'; '.join(parts)}{also}; "
            "the run goes on, the drives clip the torque")

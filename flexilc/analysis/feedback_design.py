"""``feedback=designed``: per-joint motor-side PD gains for a stated closed-loop bandwidth and damping.

The law is eq. 3's motor-side PD (:func:`flexilc.sim.feedback.motor_pd`) with the nominal model's
gravity at q_d(t_j) fed forward (``gravity_compensation: true`` in conf/feedback/designed.yaml):

.. math::

    u = K_p (q_d - \\theta) + K_d (\\dot q_d - \\dot\\theta) + g(q_d) + v .

The gains come from the nominal arm linearised at rest at the start pose q* = q_d(0) (MODEL.md, eq. 25),
one joint at a time with the other joints held: joint i sees the link inertia m = M_ii(q*) (kg·m²), the
gravity stiffness G = ∂g_i/∂q_i(q*) (N·m/rad, central differences of g), its spring K, rotor J and
frictions F1, Fm. With ℓ(s) = m s² + F1 s + G and r(s) = J s² + Fm s, the joint's link and rotor equations

.. math::

    (\\ell(s) + K)\\,\\delta q = K\\,\\delta\\theta,\\qquad
    (r(s) + K + K_p + K_d s)\\,\\delta\\theta = K\\,\\delta q

have the characteristic polynomial (divided by K, so that a rigid joint, K = ∞, is the case 1/K = 0)

.. math::

    p(s) = \\frac{\\ell(s)\\,r(s)}{K} + \\ell(s) + r(s) + \\Bigl(1 + \\frac{\\ell(s)}{K}\\Bigr)(K_p + K_d s),

of degree 4 (2 for a rigid joint) and *linear* in (K_p, K_d). The design places the roots of

.. math::

    d(s) = s^2 + 2\\zeta\\omega s + \\omega^2,\\qquad \\omega = 2\\pi f_{bw},\\quad \\zeta = \\text{damping},

exactly: d divides p, i.e. the remainder of p modulo d (degree 1) vanishes, two linear equations in
K_p and K_d solved directly. This is pole placement with numpy alone: a motor-side PD has two gains per
joint, which can place two of the four poles and no more, so neither LQR (a full state-feedback matrix)
nor python-control's ``place`` (all poles) gives these gains. For a rigid joint it is the textbook rule

.. math::

    K_p = (m + J)\\,\\omega^2 - G,\\qquad K_d = 2\\zeta\\omega\\,(m + J) - F_1 - F_m,

and the elastic joint's gains tend to it as K grows. The other two roots of an elastic joint are what the
two gains leave (near the joint's resonance); a bandwidth at which one of them is not in the left half-plane,
or is slower than the placed pair (|s| < ω: the stated bandwidth would not be the loop's), is refused with
one line: on one link of 0.5 m, 1 kg (lc = 0.25 m, I = 0.02 kg·m²), J = 0.1 kg·m², K = 500 N·m/rad that is
beyond about 12 Hz (its locked-rotor frequency is 12.4 Hz).

At rest the link sags by about K⁻¹g(q_d): the law commands the rotor to q_d, not to q_d + K⁻¹g(q_d) (that
would need (I + K_p K⁻¹) g(q_d) fed forward); the learner removes this static error with the rest.
The coupled arm, all joints along the whole reference, is what the check before trial 1 examines
(:mod:`flexilc.analysis.feedback_check`).
"""

from __future__ import annotations

import numpy as np
from numpy.polynomial import polynomial as P

from flexilc.errors import ConfigError
from flexilc.sim.feedback import LinearFeedback, motor_pd

#: What the design reads from the nominal plant.
NEEDS = ("mass_matrix", "gravity", "K", "J", "F1", "Fm")


def joint_models(plant, q_star: np.ndarray, h: float = 1e-6) -> dict:
    """Each joint's decoupled linear model at rest at ``q_star`` (rad, shape (n,)): arrays of shape (n,) ``m``
    = M_ii(q*) (kg·m²), ``G`` = ∂g_i/∂q_i(q*) (N·m/rad, central differences of step ``h`` rad), ``K``
    (N·m/rad), ``J`` (kg·m²), ``F1`` and ``Fm`` (N·m·s/rad)."""
    lacks = [name for name in NEEDS if not hasattr(plant, name)]
    if lacks:
        raise ConfigError(f"feedback.law=designed needs the plant's {', '.join(NEEDS)}; "
                          f"{type(plant).__name__} has no {', '.join(lacks)}")
    q_star = np.asarray(q_star, dtype=float)
    n = q_star.size
    G = np.empty(n)
    for i in range(n):
        d = np.zeros(n)
        d[i] = h
        G[i] = (plant.gravity(q_star + d)[i] - plant.gravity(q_star - d)[i]) / (2 * h)
    per_joint = {name: np.broadcast_to(np.asarray(getattr(plant, name), dtype=float), (n,)) for name in NEEDS[2:]}
    return {"m": np.diag(plant.mass_matrix(q_star)).copy(), "G": G, **per_joint}


def _polynomials(m, G, K, J, F1, Fm) -> tuple[np.ndarray, np.ndarray]:
    """p(s) = P0(s) + L(s)(K_p + K_d s) of one joint (module docstring): ascending coefficients of P0 and L."""
    c = 0.0 if np.isinf(K) else 1.0 / K
    ell, r = np.array([G, F1, m]), np.array([0.0, Fm, J])
    return P.polyadd(P.polyadd(c * P.polymul(ell, r), ell), r), P.polyadd([1.0], c * ell)


def place(m: float, G: float, K: float, J: float, F1: float, Fm: float, omega: float, zeta: float
          ) -> tuple[float, float, np.ndarray]:
    """Motor-side PD gains of one joint whose closed loop has the roots of s² + 2ζω s + ω².

    Parameters
    ----------
    m, G, K, J, F1, Fm : float
        The joint's model (:func:`joint_models`); ``K = inf`` for a rigid joint.
    omega : float
        Natural frequency of the placed pair, rad/s, > 0.
    zeta : float
        Its damping ratio, > 0 (≥ 1: two real roots).

    Returns
    -------
    kp : float
        N·m/rad.
    kd : float
        N·m·s/rad.
    roots : ndarray, shape (4,) or (2,)
        All roots of the joint's closed loop p(s), 1/s (the placed pair among them).
    """
    P0, L = _polynomials(m, G, K, J, F1, Fm)
    d = np.array([omega**2, 2 * zeta * omega, 1.0])

    def rem(p):
        return np.pad(P.polydiv(p, d)[1], (0, 2))[:2]
    A = np.column_stack([rem(L), rem(P.polymul([0.0, 1.0], L))])
    kp, kd = np.linalg.solve(A, -rem(P0))
    return float(kp), float(kd), P.polyroots(P.polyadd(P0, P.polymul(L, [kp, kd])))


def designed(bandwidth_hz: float, damping: float, plant, q_start) -> LinearFeedback:
    """The law of ``feedback.law=designed`` (:class:`flexilc.config.options.DesignedFeedback`): motor-side PD
    gains K_p, K_d (N·m/rad, N·m·s/rad, per joint) that place each joint's closed-loop pair at natural frequency
    2π·``bandwidth_hz`` (Hz) and damping ratio ``damping`` on the nominal ``plant`` linearised at rest at
    ``q_start`` (rad, shape (n,): q_d(0)); see the module docstring for the rule.

    Raises
    ------
    ConfigError
        A bandwidth or damping that is not a positive number, a plant without what the design reads
        (:data:`NEEDS`), or a bandwidth at which a joint's closed loop would not be stable.
    """
    for key, value, unit in (("bandwidth_hz", bandwidth_hz, " Hz"), ("damping", damping, "")):
        if not (isinstance(value, (int, float)) and np.isfinite(value) and value > 0):
            raise ConfigError(f"feedback.{key} must be a number > 0{unit}, got {value}")
    omega = 2 * np.pi * bandwidth_hz
    model = joint_models(plant, q_start)
    n = model["m"].size
    kp, kd = np.empty(n), np.empty(n)
    for i in range(n):
        joint = [model[k][i] for k in ("m", "G", "K", "J", "F1", "Fm")]
        kp[i], kd[i], roots = place(*joint, omega, damping)
        others = roots[np.argsort(np.abs(P.polyval(roots, [omega**2, 2 * damping * omega, 1.0])))[2:]]
        bad = others[(others.real >= 0) | (np.abs(others) < omega)]
        if not np.all(roots.real < 0) or bad.size:
            worst = roots[np.argmax(roots.real)] if np.any(roots.real >= 0) else bad[0]
            raise ConfigError(
                f"feedback.bandwidth_hz = {bandwidth_hz:g} Hz is too fast for a motor-side PD on joint {i + 1}: its "
                f"closed loop at the start pose would have a pole at {worst.real:+.3g}{worst.imag:+.3g}j 1/s, "
                f"{'unstable' if worst.real >= 0 else 'slower than the placed pair'} (the joint's locked-rotor frequency "
                f"sqrt(K/M_ii) is {np.sqrt(abs(joint[2] / joint[0])) / (2 * np.pi):.3g} Hz); lower feedback.bandwidth_hz")
    law = motor_pd(kp, kd, n)
    return LinearFeedback(gains=law.gains, name=f"designed[{bandwidth_hz:g} Hz, damping {damping:g}]")

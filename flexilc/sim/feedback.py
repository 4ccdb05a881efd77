"""Stabilising feedback laws u_1 of eq. 2, all in one linear form.

Every law here is

.. math::

    u = P_q (q_d - q) + P_\\theta (q_d - \\theta) + D_{ref}\\,\\dot q_d
        - D_q \\dot q - D_\\theta \\dot\\theta + v

with diagonal gains, evaluated inside the integrator at every Runge–Kutta stage. The
named laws only choose the five gain vectors, so adding a law means adding a constructor,
not a kernel.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from flexilc.errors import ConfigError


@dataclass(frozen=True)
class LinearFeedback:
    """Gains of the linear feedback form above.

    Parameters
    ----------
    gains : ndarray, shape (5, n)
        Rows P_q, P_θ (N·m/rad), D_ref, D_q, D_θ (N·m·s/rad), one column per joint.
    name : str
        Human-readable name of the law.
    """

    gains: np.ndarray
    name: str

    def torque(self, x: np.ndarray, qd: np.ndarray, dqd: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Motor torque u, N·m, shape (n,), for state ``x`` (shape (4n,)) — NumPy twin of the kernel."""
        n = self.gains.shape[1]
        q, dq, th, dth = x[:n], x[n:2 * n], x[2 * n:3 * n], x[3 * n:]
        P_q, P_th, D_ref, D_q, D_th = self.gains
        return P_q * (qd - q) + P_th * (qd - th) + D_ref * dqd - D_q * dq - D_th * dth + v


def _diag(name: str, value, n: int) -> np.ndarray:
    arr = np.asarray(value, dtype=float).ravel()
    if arr.size == 1:
        arr = np.full(n, arr[0])
    if arr.size != n or not np.all(np.isfinite(arr)):
        raise ConfigError(f"feedback.{name} must be a number or {n} numbers, got {value}")
    return arr


def link_pd(k1, k2, k3, signs: str = "stabilising", n: int = 2) -> LinearFeedback:
    """Link-side PD of the example, eq. 26, gains k1', k2', k3'.

    ``signs="stabilising"`` (default): ``u = k1'(q_d − q) − k2' dq − k3'(dth − dq) + v``.
    ``signs="printed"``: eq. 26 as typeset, ``u = k1'(q − q_d) − k2' dq + k3'(dth − dq) + v``,
    whose closed loop is unstable (at the start pose of the paper's plant: real poles +3.47 and
    +3.59, complex +20.58 ± 40.67j and +20.91 ± 56.66j 1/s).
    """
    k1, k2, k3 = _diag("k1", k1, n), _diag("k2", k2, n), _diag("k3", k3, n)
    zero = np.zeros(n)
    if signs == "stabilising":
        gains = np.stack([k1, zero, zero, k2 - k3, k3])
    elif signs == "printed":
        gains = np.stack([-k1, zero, zero, k2 + k3, -k3])
    else:
        raise ConfigError(f"feedback.signs must be 'stabilising' or 'printed', got {signs!r}")
    return LinearFeedback(gains=gains, name=f"link_pd[{signs}]")


def motor_pd(kp, kd, n: int = 2) -> LinearFeedback:
    """Motor-side PD of section 2, eq. 3: ``u = Kp (q_d − th) + Kd (dq_d − dth) + v``."""
    kp, kd = _diag("kp", kp, n), _diag("kd", kd, n)
    zero = np.zeros(n)
    return LinearFeedback(gains=np.stack([zero, kp, kd, zero, kd]), name="motor_pd")

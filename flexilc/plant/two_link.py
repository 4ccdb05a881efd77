"""Two-link planar arm with elastic joints (reduced model, point masses at the link tips).

This is the plant of the paper's numerical example (eq. 25) as fixed by MODEL.md:

.. math::

    M(q)\\ddot q + c(q,\\dot q) + g(q) + K(q-\\theta) + F_1\\dot q = 0, \\qquad
    J\\ddot\\theta - K(q-\\theta) + F_m\\dot\\theta = u

The printed β + g vector of the paper has three typesetting errors (the sign of the
first Coriolis term, the missing square on dq1 and ``cos q2`` for the gravity of link 1);
the terms here are the energy-conserving ones.

State layout (shared by every elastic-joint plant in flexilc): ``x = (q, dq, th, dth)``,
each block of length ``n_joints``; angles in rad, rates in rad/s.
"""

from __future__ import annotations

from dataclasses import dataclass, fields, replace

import numpy as np

from flexilc.errors import ConfigError
from flexilc.jit import njit_cached
from flexilc.plant.chain import torque_limits

#: Offsets of the per-joint blocks in the packed kernel vector
#: (m1, m2, L1, L2, g, J1, J2, K1, K2, F1_1, F1_2, Fm_1, Fm_2), see :meth:`TwoLinkElastic.kernel_params`.
P_J, P_K, P_F1, P_FM = 5, 7, 9, 11


@njit_cached(inline="always", error_model="numpy")
def accel(p, x, u, ddq, ddth):
    """Link and rotor accelerations of eq. 25 for one state, compiled.

    Parameters
    ----------
    p : ndarray, shape (13,)
        Packed parameters (:meth:`TwoLinkElastic.kernel_params`).
    x : ndarray, shape (8,)
        State (q, dq, th, dth), rad and rad/s.
    u : ndarray, shape (2,)
        Motor torques, N·m.
    ddq, ddth : ndarray, shape (2,)
        Outputs: link and rotor accelerations, rad/s².
    """
    m1, m2, L1, L2, g = p[0], p[1], p[2], p[3], p[4]
    q1, q2, dq1, dq2 = x[0], x[1], x[2], x[3]
    s2, c2 = np.sin(q2), np.cos(q2)
    c1, c12 = np.cos(q1), np.cos(q1 + q2)
    a = m2 * L2 * L2
    b = m2 * L1 * L2
    m11 = (m1 + m2) * L1 * L1 + a + 2.0 * b * c2
    m12 = a + b * c2
    m22 = a
    h = b * s2
    s1 = p[P_K] * (x[4] - q1)
    s2k = p[P_K + 1] * (x[5] - q2)
    # M ddq = -c - g - K(q - th) - F1 dq
    r1 = h * (2.0 * dq1 * dq2 + dq2 * dq2) - ((m1 + m2) * g * L1 * c1 + m2 * g * L2 * c12) + s1 - p[P_F1] * dq1
    r2 = -h * dq1 * dq1 - m2 * g * L2 * c12 + s2k - p[P_F1 + 1] * dq2
    det = m11 * m22 - m12 * m12
    ddq[0] = (m22 * r1 - m12 * r2) / det
    ddq[1] = (m11 * r2 - m12 * r1) / det
    # J ddth = u + K(q - th) - Fm dth
    ddth[0] = (u[0] - s1 - p[P_FM] * x[6]) / p[P_J]
    ddth[1] = (u[1] - s2k - p[P_FM + 1] * x[7]) / p[P_J + 1]


@dataclass(frozen=True)
class TwoLinkElastic:
    """Physical parameters of the two-link elastic-joint arm (eq. 25).

    Parameters
    ----------
    m1, m2 : float
        Point masses at the tips of link 1 and link 2, kg (> 0).
    L1, L2 : float
        Link lengths, m (> 0).
    g : float
        Gravity, m/s² (≥ 0), acting along −y; q1 is measured from the horizontal.
    J : tuple of 2 float
        Rotor inertias (diagonal of J, the paper's R), kg·m² (> 0).
    K : tuple of 2 float
        Joint stiffnesses (diagonal of K), N·m/rad (> 0).
    F1, Fm : tuple of 2 float
        Viscous friction at the link and motor side, N·m·s/rad (≥ 0).
    u_max : tuple of 2 float, optional
        The drives' torque limits, N·m (> 0; ``inf`` or None: no limit): the drive applies
        clip(u, −u_max, u_max) of the commanded torque u (:mod:`flexilc.sim.kernel`).
    """

    m1: float = 0.5
    m2: float = 0.5
    L1: float = 1.0
    L2: float = 0.8
    g: float = 9.8
    J: tuple = (5.0, 5.0)
    K: tuple = (1000.0, 1000.0)
    F1: tuple = (0.0, 0.0)
    Fm: tuple = (0.0, 0.0)
    u_max: tuple | None = None

    n_joints = 2
    #: Compiled accelerations, bound into the RK4 kernels by :func:`flexilc.sim.kernel.compiled_for`.
    accel = staticmethod(accel)

    def __post_init__(self):
        for name in ("J", "K", "F1", "Fm"):
            val = tuple(float(x) for x in np.atleast_1d(getattr(self, name)))
            if len(val) == 1:
                val = val * 2
            if len(val) != 2:
                raise ConfigError(f"plant.{name} must have 2 entries (one per joint), got {list(val)}")
            object.__setattr__(self, name, val)
        object.__setattr__(self, "u_max", torque_limits(self.u_max, 2))
        positive = {"m1": self.m1, "m2": self.m2, "L1": self.L1, "L2": self.L2}
        positive.update({f"J[{i}]": v for i, v in enumerate(self.J)})
        positive.update({f"K[{i}]": v for i, v in enumerate(self.K)})
        for name, val in positive.items():
            if not np.isfinite(val) or val <= 0:
                raise ConfigError(f"plant.{name} must be a positive number, got {val}")
        nonneg = {"g": self.g}
        nonneg.update({f"F1[{i}]": v for i, v in enumerate(self.F1)})
        nonneg.update({f"Fm[{i}]": v for i, v in enumerate(self.Fm)})
        for name, val in nonneg.items():
            if not np.isfinite(val) or val < 0:
                raise ConfigError(f"plant.{name} must be a non-negative number, got {val}")

    # ------------------------------------------------------------------ packing
    def kernel_params(self) -> np.ndarray:
        """Parameters packed for :func:`accel`, shape (13,)."""
        return np.array([self.m1, self.m2, self.L1, self.L2, self.g, *self.J, *self.K, *self.F1, *self.Fm],
                        dtype=np.float64)

    def scaled(self, factors: dict[str, float]) -> TwoLinkElastic:
        """A copy with some parameters multiplied by factors, e.g. ``{"m2": 1.2}``; ``m`` scales both link
        masses (as a chain's ``m`` scales every body).

        Used by scenarios to make the true plant differ from the nominal one.
        """
        names = {f.name for f in fields(self)}
        changes = {}
        for key, factor in factors.items():
            for name in ("m1", "m2") if key == "m" else (key,):
                if name not in names:
                    raise ConfigError(f"scenario.plant_factors: unknown plant parameter {name!r} "
                                      f"(known: {', '.join(sorted(names | {'m'}))})")
                val = changes.get(name, getattr(self, name))
                changes[name] = tuple(factor * x for x in val) if isinstance(val, tuple) else factor * val
        return replace(self, **changes)

    # ---------------------------------------------------------- model terms (NumPy)
    # Each takes one sample (q of shape (2,)) or many (shape (N, 2)): the joints are the last axis.
    def _inertia(self, q: np.ndarray) -> tuple:
        """The entries m11, m12 (= m21), m22 of M(q), kg·m², each of q's leading shape."""
        m1, m2, L1, L2 = self.m1, self.m2, self.L1, self.L2
        c2 = np.cos(q[..., 1])
        m11 = (m1 + m2) * L1**2 + m2 * L2**2 + 2 * m2 * L1 * L2 * c2
        m12 = m2 * L2**2 + m2 * L1 * L2 * c2
        return m11, m12, m2 * L2**2

    def mass_matrix(self, q: np.ndarray) -> np.ndarray:
        """Link inertia matrix M(q) of eq. 25, kg·m², shape (2, 2)."""
        m11, m12, m22 = self._inertia(q)
        return np.array([[m11, m12], [m12, m22]])

    def coriolis(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """Centrifugal and Coriolis torques c(q, dq) = β(q, dq), N·m, shape (2,) (or (N, 2))."""
        h = self.m2 * self.L1 * self.L2 * np.sin(q[..., 1])
        return np.stack([-h * (2 * dq[..., 0] * dq[..., 1] + dq[..., 1] ** 2), h * dq[..., 0] ** 2], axis=-1)

    def gravity(self, q: np.ndarray) -> np.ndarray:
        """Gravity torques g(q), N·m, shape (2,) (or (N, 2))."""
        m1, m2, L1, L2, g = self.m1, self.m2, self.L1, self.L2, self.g
        c12 = np.cos(q[..., 0] + q[..., 1])
        return np.stack([(m1 + m2) * g * L1 * np.cos(q[..., 0]) + m2 * g * L2 * c12, m2 * g * L2 * c12], axis=-1)

    def bias(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """c(q, dq) + g(q), N·m, shape (2,) (as :meth:`flexilc.plant.chain.ElasticChain.bias`)."""
        return self.coriolis(q, dq) + self.gravity(q)

    def rigid_torque(self, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray) -> np.ndarray:
        """M(q) ddq + c(q, dq) + g(q) of eq. 25's link equation along samples (N, 2) of q (rad), dq (rad/s) and
        ddq (rad/s²), all samples at once; N·m, shape (N, 2): the terms above, per sample as :meth:`mass_matrix`
        @ ddq + :meth:`bias`. :func:`flexilc.analysis.feasibility.link_torque` uses it."""
        m11, m12, m22 = self._inertia(q)
        inertial = np.stack([m11 * ddq[..., 0] + m12 * ddq[..., 1], m12 * ddq[..., 0] + m22 * ddq[..., 1]], axis=-1)
        return inertial + self.bias(q, dq)

    def rest_state(self, q0: np.ndarray) -> np.ndarray:
        """State at rest under gravity with links at ``q0``: th = q0 + K⁻¹ g(q0), shape (8,)."""
        q0 = np.asarray(q0, dtype=float)
        th0 = q0 + self.gravity(q0) / np.asarray(self.K)
        return np.concatenate([q0, np.zeros(2), th0, np.zeros(2)])

    def energy(self, x: np.ndarray) -> np.ndarray:
        """Total mechanical energy, J, for states of shape (..., 8).

        ½dqᵀM dq + ½dthᵀJ dth + ½(q−th)ᵀK(q−th) + potential of the link masses.
        It is constant along trajectories with u = 0 and no friction.
        """
        x = np.atleast_2d(x)
        q, dq, th, dth = x[:, 0:2], x[:, 2:4], x[:, 4:6], x[:, 6:8]
        e = np.empty(len(x))
        for i in range(len(x)):
            M = self.mass_matrix(q[i])
            e[i] = 0.5 * dq[i] @ M @ dq[i]
        J, K = np.asarray(self.J), np.asarray(self.K)
        e += 0.5 * np.sum(J * dth**2, axis=1) + 0.5 * np.sum(K * (q - th) ** 2, axis=1)
        e += (self.m1 + self.m2) * self.g * self.L1 * np.sin(q[:, 0]) + self.m2 * self.g * self.L2 * np.sin(q[:, 0] + q[:, 1])
        return e

"""Serial chain of revolute joints, each elastic: the reduced model of MODEL.md for any arm.

.. math::

    M(q)\\ddot q + c(q,\\dot q) + g(q) + K(q-\\theta) + F_1\\dot q = 0, \\qquad
    J\\ddot\\theta - K(q-\\theta) + F_m\\dot\\theta = u

The rigid-body terms come from a recursive Newton–Euler pass (:func:`rnea`) over the chain in
world coordinates: c + g is one pass with ddq = 0, and column j of M a pass with dq = 0,
ddq = e_j and no gravity; M ddq = r is then solved by Cholesky. The chain is given as
Pinocchio gives it (and the tests compare with ``pin.rnea`` / ``pin.aba``): for each joint i,
its placement in the frame of joint i − 1 (rotation and translation), its unit axis in its own
frame, and the mass, centre of mass and inertia about the centre of mass of the body it moves,
in that frame. :func:`flexilc.plant.planar.planar_chain` and :func:`flexilc.plant.urdf.urdf_chain`
build one. State layout as for every plant: ``x = (q, dq, th, dth)``, each of length n.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field, replace

import numpy as np
from numba import njit

from flexilc.errors import ConfigError
from flexilc.jit import njit_cached

#: Kernel vector layout: n, gravity (3), then per joint ROT (9, row-major), POS (3), AXIS (3),
#: MASS (1), COM (3), INERTIA (9); then J, K, F1, Fm (n each). See :meth:`ElasticChain.kernel_params`.
HEAD, PER_JOINT = 4, 28
ROT, POS, AXIS, MASS, COM, INERTIA = 0, 9, 12, 15, 16, 19


@njit_cached(error_model="numpy")
def _kinematics(p, q, R, o, z, r, Iw, Rj, Rq):
    """World pose of every joint frame for link angles q (rad, shape (n,)).

    Fills R (n, 3, 3) rotations, o (n, 3) joint origins, z (n, 3) joint axes, r (n, 3) centre of
    mass minus origin (m) and Iw (n, 3, 3) inertias about the centre of mass (kg·m²), world frame;
    Rj and Rq (3, 3) are work arrays.
    """
    n = int(p[0])
    for i in range(n):
        b = HEAD + PER_JOINT * i
        for a in range(3):  # frame of joint i before its rotation: joint i − 1's frame times the placement
            if i == 0:
                o[i, a] = p[b + POS + a]
                for c in range(3):
                    Rj[a, c] = p[b + ROT + 3 * a + c]
            else:
                o[i, a] = o[i - 1, a]
                for c in range(3):
                    o[i, a] += R[i - 1, a, c] * p[b + POS + c]
                    s = 0.0
                    for m in range(3):
                        s += R[i - 1, a, m] * p[b + ROT + 3 * m + c]
                    Rj[a, c] = s
        ax, ay, az = p[b + AXIS], p[b + AXIS + 1], p[b + AXIS + 2]
        cq, sq = np.cos(q[i]), np.sin(q[i])
        w = 1.0 - cq
        Rq[0, 0], Rq[0, 1], Rq[0, 2] = cq + ax * ax * w, ax * ay * w - az * sq, ax * az * w + ay * sq
        Rq[1, 0], Rq[1, 1], Rq[1, 2] = ay * ax * w + az * sq, cq + ay * ay * w, ay * az * w - ax * sq
        Rq[2, 0], Rq[2, 1], Rq[2, 2] = az * ax * w - ay * sq, az * ay * w + ax * sq, cq + az * az * w
        for a in range(3):
            for c in range(3):
                s = 0.0
                for m in range(3):
                    s += Rj[a, m] * Rq[m, c]
                R[i, a, c] = s
        for a in range(3):
            z[i, a] = Rj[a, 0] * ax + Rj[a, 1] * ay + Rj[a, 2] * az
            r[i, a] = R[i, a, 0] * p[b + COM] + R[i, a, 1] * p[b + COM + 1] + R[i, a, 2] * p[b + COM + 2]
        for a in range(3):  # Iw = R I Rᵀ
            for c in range(3):
                s = 0.0
                for m in range(3):
                    for k in range(3):
                        s += R[i, a, m] * p[b + INERTIA + 3 * m + k] * R[i, c, k]
                Iw[i, a, c] = s


@njit(inline="always")
def _cross(a, b, out):
    out[0] = a[1] * b[2] - a[2] * b[1]
    out[1] = a[2] * b[0] - a[0] * b[2]
    out[2] = a[0] * b[1] - a[1] * b[0]


@njit_cached(error_model="numpy")
def rnea(p, o, z, r, Iw, dq, ddq, gravity_on, tau, F, N, work):
    """Joint torques τ = M(q) ddq + c(q, dq) + g(q) (gravity only if ``gravity_on``), N·m, into ``tau``.

    ``o, z, r, Iw`` from :func:`_kinematics` at q; ``F`` and ``N`` (n, 3) are work arrays
    (force and moment about the centre of mass of each body), ``work`` (8, 3) another.
    """
    n = int(p[0])
    w, dw, ao, tmp, tmp2, zq, f, nm = work[0], work[1], work[2], work[3], work[4], work[5], work[6], work[7]
    work[:] = 0.0
    if gravity_on:
        for a in range(3):
            ao[a] = -p[1 + a]
    for i in range(n):
        if i > 0:  # acceleration of o_i, a point of body i − 1
            for a in range(3):
                tmp2[a] = o[i, a] - o[i - 1, a]
            _cross(dw, tmp2, tmp)
            for a in range(3):
                ao[a] += tmp[a]
            _cross(w, tmp2, tmp)
            _cross(w, tmp, tmp2)
            for a in range(3):
                ao[a] += tmp2[a]
        for a in range(3):
            zq[a] = z[i, a] * dq[i]
        _cross(w, zq, tmp)
        for a in range(3):
            dw[a] += z[i, a] * ddq[i] + tmp[a]
            w[a] += zq[a]
        _cross(dw, r[i], tmp)
        for a in range(3):
            F[i, a] = ao[a] + tmp[a]
        _cross(w, r[i], tmp)
        _cross(w, tmp, tmp2)
        m = p[HEAD + PER_JOINT * i + MASS]
        for a in range(3):
            F[i, a] = m * (F[i, a] + tmp2[a])
            tmp[a] = Iw[i, a, 0] * w[0] + Iw[i, a, 1] * w[1] + Iw[i, a, 2] * w[2]
        _cross(w, tmp, tmp2)
        for a in range(3):
            N[i, a] = Iw[i, a, 0] * dw[0] + Iw[i, a, 1] * dw[1] + Iw[i, a, 2] * dw[2] + tmp2[a]
    # f, nm: force and moment (about o_{i+1}) that body i + 1 takes from body i
    for i in range(n - 1, -1, -1):
        if i < n - 1:
            for a in range(3):
                tmp2[a] = o[i + 1, a] - o[i, a]
            _cross(tmp2, f, tmp)
            for a in range(3):
                nm[a] += tmp[a]
        _cross(r[i], F[i], tmp)
        for a in range(3):
            nm[a] += N[i, a] + tmp[a]
            f[a] += F[i, a]
        tau[i] = z[i, 0] * nm[0] + z[i, 1] * nm[1] + z[i, 2] * nm[2]


def workspace_size(n: int) -> int:
    """Length of the flat work array that :func:`rigid_terms` needs for n joints."""
    return n * (9 + 9 + 3 * 5) + 3 * n + 8 * 3 + 18


@njit_cached(error_model="numpy")
def rigid_terms(p, q, dq, M, b, ws):
    """M(q) (n, n), kg·m², and b = c(q, dq) + g(q) (n,), N·m, written into ``M`` and ``b``;
    ``ws`` is a flat work array of :func:`workspace_size` (n) entries (one allocation per call site)."""
    n = int(p[0])
    R, Iw = ws[0:9 * n].reshape((n, 3, 3)), ws[9 * n:18 * n].reshape((n, 3, 3))
    o, z, r = ws[18 * n:21 * n].reshape((n, 3)), ws[21 * n:24 * n].reshape((n, 3)), ws[24 * n:27 * n].reshape((n, 3))
    F, N = ws[27 * n:30 * n].reshape((n, 3)), ws[30 * n:33 * n].reshape((n, 3))
    zero, e, col = ws[33 * n:34 * n], ws[34 * n:35 * n], ws[35 * n:36 * n]
    work = ws[36 * n:36 * n + 24].reshape((8, 3))
    Rj, Rq = ws[36 * n + 24:36 * n + 33].reshape((3, 3)), ws[36 * n + 33:36 * n + 42].reshape((3, 3))
    _kinematics(p, q, R, o, z, r, Iw, Rj, Rq)
    zero[:] = 0.0
    e[:] = 0.0
    rnea(p, o, z, r, Iw, dq, zero, True, b, F, N, work)
    for j in range(n):
        e[j] = 1.0
        rnea(p, o, z, r, Iw, zero, e, False, col, F, N, work)
        e[j] = 0.0
        for i in range(n):
            M[i, j] = col[i]


@njit_cached(error_model="numpy")
def accel(p, x, u, ddq, ddth):
    """Link and rotor accelerations of the elastic chain for one state (same contract as
    :func:`flexilc.plant.two_link.accel`): x (4n,), u (n,) N·m, outputs ddq and ddth (n,) rad/s²."""
    n = int(p[0])
    q, dq = x[:n], x[n:2 * n]
    buf = np.empty(n * n + n + 36 * n + 42)
    M, b = buf[:n * n].reshape((n, n)), buf[n * n:n * n + n]
    rigid_terms(p, q, dq, M, b, buf[n * n + n:])
    off = HEAD + PER_JOINT * n
    for i in range(n):
        spring = p[off + n + i] * (x[2 * n + i] - x[i])
        b[i] = spring - p[off + 2 * n + i] * dq[i] - b[i]
        ddth[i] = (u[i] - spring - p[off + 3 * n + i] * x[3 * n + i]) / p[off + i]
    for j in range(n):  # Cholesky M = L Lᵀ in place (lower triangle)
        s = M[j, j]
        for k in range(j):
            s -= M[j, k] * M[j, k]
        M[j, j] = np.sqrt(s)
        for i in range(j + 1, n):
            s = M[i, j]
            for k in range(j):
                s -= M[i, k] * M[j, k]
            M[i, j] = s / M[j, j]
    for i in range(n):
        s = b[i]
        for k in range(i):
            s -= M[i, k] * ddq[k]
        ddq[i] = s / M[i, i]
    for i in range(n - 1, -1, -1):
        s = ddq[i]
        for k in range(i + 1, n):
            s -= M[k, i] * ddq[k]
        ddq[i] = s / M[i, i]


def _per_joint(name: str, value, n: int, positive: bool, size: str = "", none: str = "") -> tuple:
    """``value`` as n numbers (one number is for every joint); ``size`` says where n comes from; ``none``,
    if given, lets ``inf`` through and is what it means (``no limit``)."""
    arr = np.atleast_1d(np.asarray(value, dtype=float)).ravel()
    if arr.size == 1:
        arr = np.full(n, arr[0])
    if arr.size != n:
        raise ConfigError(f"plant.{name} has {arr.size} entries but {size or f'the arm has {n} joints'}: give one number "
                          f"or {n} (one per joint), got {arr.tolist()}")
    for i, v in enumerate(arr):
        if np.isnan(v) or (np.isinf(v) and not (none and v > 0)) or (v <= 0 if positive else v < 0):
            kind = "a positive" if positive else "a non-negative"
            raise ConfigError(f"plant.{name}[{i}] must be {kind} number{f' (inf: {none})' if none else ''}, got {v}")
    return tuple(arr.tolist())


def torque_limits(value, n: int, size: str = "") -> tuple:
    """The drives' torque limits u_max, N·m, as n numbers, ``inf`` where a joint has none.

    Parameters
    ----------
    value : None, float or sequence of float
        The config's ``plant.u_max``: None for no limit on any joint, one number for every joint or n;
        ``inf`` for no limit on a joint.
    n : int
        Joints of the arm.
    size : str
        Where n comes from, for the error (default: "the arm has n joints").

    Raises
    ------
    ConfigError
        One line naming the value: a count other than 1 or n, or a limit not > 0 (zero, negative, NaN).
    """
    return (np.inf,) * n if value is None else _per_joint("u_max", value, n, True, size, none="no limit")


@dataclass(frozen=True)
class ElasticChain:
    """An n-joint serial chain of revolute joints with elastic transmissions.

    Parameters
    ----------
    rotation : ndarray, shape (n, 3, 3)
        Placement rotation of joint i in the frame of joint i − 1 (the world for i = 0).
    translation : ndarray, shape (n, 3)
        Placement of joint i's origin in the frame of joint i − 1, m.
    axis : ndarray, shape (n, 3)
        Unit rotation axis of joint i in its own frame.
    mass : ndarray, shape (n,)
        Mass of the body moved by joint i, kg (≥ 0; the chain's inertia matrix must be positive definite).
    com : ndarray, shape (n, 3)
        Its centre of mass in the frame of joint i, m.
    inertia : ndarray, shape (n, 3, 3)
        Its inertia about the centre of mass in the frame of joint i, kg·m².
    g_world : ndarray, shape (3,)
        Gravity acceleration in the world frame, m/s².
    J, K : tuple of n float
        Rotor inertias, kg·m², and joint stiffnesses, N·m/rad (> 0).
    F1, Fm : tuple of n float
        Link- and motor-side viscous friction, N·m·s/rad (≥ 0).
    u_max : tuple of n float, optional
        The drives' torque limits, N·m (> 0; ``inf`` or None: no limit): the drive applies
        clip(u, −u_max, u_max) of the commanded torque u (:mod:`flexilc.sim.kernel`).
    name : str
        What the chain is (``planar_chain``, the URDF's robot name), for messages.
    """

    rotation: np.ndarray
    translation: np.ndarray
    axis: np.ndarray
    mass: np.ndarray
    com: np.ndarray
    inertia: np.ndarray
    g_world: np.ndarray
    J: tuple
    K: tuple
    F1: tuple = ()
    Fm: tuple = ()
    u_max: tuple | None = None
    name: str = "chain"
    _packed: np.ndarray = field(init=False, repr=False, compare=False)

    #: Compiled accelerations, bound into the RK4 kernels by :func:`flexilc.sim.kernel.compiled_for`.
    accel = staticmethod(accel)

    def __post_init__(self):
        n = len(self.mass)
        arrays = {"rotation": (n, 3, 3), "translation": (n, 3), "axis": (n, 3), "mass": (n,), "com": (n, 3),
                  "inertia": (n, 3, 3), "g_world": (3,)}
        for key, shape in arrays.items():
            val = np.array(getattr(self, key), dtype=float)
            if val.shape != shape or not np.all(np.isfinite(val)):
                raise ConfigError(f"plant {self.name}: {key} must be finite with shape {shape}, got shape {val.shape}")
            val.setflags(write=False)
            object.__setattr__(self, key, val)
        if n < 1:
            raise ConfigError(f"plant {self.name}: a chain needs at least one joint")
        if np.any(self.mass < 0):
            raise ConfigError(f"plant {self.name}: masses must be ≥ 0 kg, got {self.mass.tolist()}")
        if not np.allclose(np.linalg.norm(self.axis, axis=1), 1.0, atol=1e-9):
            raise ConfigError(f"plant {self.name}: joint axes must be unit vectors")
        object.__setattr__(self, "J", _per_joint("J", self.J, n, True))
        object.__setattr__(self, "K", _per_joint("K", self.K, n, True))
        object.__setattr__(self, "F1", _per_joint("F1", self.F1 or 0.0, n, False))
        object.__setattr__(self, "Fm", _per_joint("Fm", self.Fm or 0.0, n, False))
        object.__setattr__(self, "u_max", torque_limits(self.u_max, n))
        per_joint = np.concatenate([self.rotation.reshape(n, 9), self.translation, self.axis, self.mass[:, None],
                                    self.com, self.inertia.reshape(n, 9)], axis=1)
        packed = np.concatenate([[n], self.g_world, per_joint.ravel(), self.J, self.K, self.F1, self.Fm])
        object.__setattr__(self, "_packed", np.ascontiguousarray(packed, dtype=np.float64))
        M = self.mass_matrix(np.zeros(n))
        if not np.all(np.linalg.eigvalsh(0.5 * (M + M.T)) > 0):
            raise ConfigError(f"plant {self.name}: the inertia matrix is singular (a joint moves no mass or inertia)")

    @property
    def n_joints(self) -> int:
        return len(self.mass)

    def kernel_params(self) -> np.ndarray:
        """Parameters packed for :func:`accel`, shape (4 + 28 n + 4 n,)."""
        return self._packed

    def scaled(self, factors: dict[str, float]) -> ElasticChain:
        """A copy with parameters multiplied by factors (scenarios' plant mismatch).

        Keys: ``m`` (every body) or ``m<i>`` (body i, 1-based) scale mass and inertia together,
        a heavier body of the same shape; ``J``, ``K``, ``F1``, ``Fm`` (every joint) or with an index.
        """
        values = {"m": self.mass.copy(), "J": np.array(self.J), "K": np.array(self.K),
                  "F1": np.array(self.F1), "Fm": np.array(self.Fm)}
        inertia = self.inertia.copy()
        for key, factor in factors.items():
            match = re.fullmatch(r"(m|J|K|F1|Fm)(\d*)", key)
            idx = int(match.group(2)) - 1 if match and match.group(2) else None
            if match is None or (idx is not None and not 0 <= idx < self.n_joints):
                raise ConfigError(f"scenario.plant_factors: unknown plant parameter {key!r} for a {self.n_joints}-joint "
                                  "chain (known: m, J, K, F1, Fm, each alone or with a joint number, e.g. m2)")
            sel = slice(None) if idx is None else idx
            values[match.group(1)][sel] *= factor
            if match.group(1) == "m":
                inertia[sel] *= factor
        return replace(self, mass=values["m"], inertia=inertia, J=tuple(values["J"]), K=tuple(values["K"]),
                       F1=tuple(values["F1"]), Fm=tuple(values["Fm"]))

    # ---------------------------------------------------------- model terms (NumPy callers)
    def _rigid(self, q, dq) -> tuple[np.ndarray, np.ndarray]:
        n = self.n_joints
        M, b = np.empty((n, n)), np.empty(n)
        rigid_terms(self._packed, np.ascontiguousarray(q, dtype=float), np.ascontiguousarray(dq, dtype=float), M, b,
                    np.empty(workspace_size(n)))
        return M, b

    def mass_matrix(self, q: np.ndarray) -> np.ndarray:
        """M(q), kg·m², shape (n, n)."""
        return self._rigid(q, np.zeros(self.n_joints))[0]

    def bias(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """c(q, dq) + g(q), N·m, shape (n,)."""
        return self._rigid(q, dq)[1]

    def gravity(self, q: np.ndarray) -> np.ndarray:
        """Gravity torques g(q), N·m, shape (n,)."""
        return self.bias(q, np.zeros(self.n_joints))

    def rest_state(self, q0: np.ndarray) -> np.ndarray:
        """State at rest under gravity with links at ``q0``: th = q0 + K⁻¹ g(q0), shape (4n,)."""
        q0 = np.asarray(q0, dtype=float)
        n = self.n_joints
        return np.concatenate([q0, np.zeros(n), q0 + self.gravity(q0) / np.asarray(self.K), np.zeros(n)])

    def potential(self, q: np.ndarray) -> float:
        """Potential energy of the bodies, −Σ m_i g_world·c_i, J."""
        n = self.n_joints
        R, Iw = np.empty((n, 3, 3)), np.empty((n, 3, 3))
        o, z, r = np.empty((n, 3)), np.empty((n, 3)), np.empty((n, 3))
        _kinematics(self._packed, np.ascontiguousarray(q, dtype=float), R, o, z, r, Iw, np.empty((3, 3)), np.empty((3, 3)))
        return float(-np.sum(self.mass * ((o + r) @ self.g_world)))

    def energy(self, x: np.ndarray) -> np.ndarray:
        """Total mechanical energy, J, for states of shape (..., 4n); constant for u = 0 without friction."""
        x = np.atleast_2d(x)
        n = self.n_joints
        J, K = np.asarray(self.J), np.asarray(self.K)
        e = np.empty(len(x))
        for i, xi in enumerate(x):
            q, dq, th, dth = xi[:n], xi[n:2 * n], xi[2 * n:3 * n], xi[3 * n:]
            e[i] = (0.5 * dq @ self.mass_matrix(q) @ dq + 0.5 * np.sum(J * dth**2) + 0.5 * np.sum(K * (q - th) ** 2)
                    + self.potential(q))
        return e

"""Compiled fixed-step RK4 for one trial of an elastic-joint arm under linear feedback.

Conventions (MODEL.md): the learning input v is held over each step (zero-order hold),
the feedback law and the reference are evaluated at every stage time, and the measured
signals at sample j are the state x(t_j) and the link acceleration given by the model at
x(t_j) and v(t_j), which is also the first RK4 stage.

Each plant class names its compiled accelerations as the class attribute ``accel``
(``accel(p, x, u, ddq, ddth)``, see :func:`flexilc.plant.two_link.accel`); :func:`kernels_for`
compiles the trial, step-Jacobian and acceleration-Jacobian kernels around it, once per plant
class and process, with an on-disk cache per plant (:mod:`flexilc.sim.kernel_cache`). Binding
the plant at compile time lets LLVM inline it: a compiled function passed as an argument is
recompiled in every process, and a runtime branch on a plant code made a trial 2.2× slower
than the C twin instead of about 1.1×.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from flexilc.errors import ConfigError
from flexilc.jit import njit_cached
from flexilc.reference.cosine import evaluate as reference_at
from flexilc.sim.kernel_cache import cached_njit, source_stamp


@dataclass(frozen=True)
class Kernels:
    """The compiled kernels of one plant: :func:`rk4_trial`, :func:`rk4_step_jacobians`, :func:`accel_jacobians`
    (their docstrings are on the factory's functions below)."""

    rk4_trial: object
    rk4_step_jacobians: object
    accel_jacobians: object


_KERNELS: dict[type, Kernels] = {}


def kernels_for(plant) -> Kernels:
    """The compiled kernels of ``plant``'s class, compiled (or loaded from disk) on first use.

    Raises
    ------
    ConfigError
        If the class has no compiled ``accel`` (a plant without a kernel is never simulated with
        another plant's physics).
    """
    cls = type(plant)
    if cls not in _KERNELS:
        accel = getattr(cls, "accel", None)
        if accel is None or not hasattr(accel, "py_func"):
            raise ConfigError(f"plant {cls.__name__} has no compiled kernel: give the class an `accel` attribute, "
                              "a numba function accel(p, x, u, ddq, ddth) (see flexilc/plant/two_link.py)")
        key = f"{cls.__module__}.{cls.__qualname__}".replace(".", "_")
        _KERNELS[cls] = make_kernels(accel, key, source_stamp(accel))
    return _KERNELS[cls]


def make_kernels(plant_accel, plant_key: str, plant_stamp: str) -> Kernels:
    """Compile the kernels around ``plant_accel``; ``plant_key`` names the on-disk cache."""

    def cached(func):
        return cached_njit(func, plant_key, plant_stamp, error_model="numpy")

    @njit(inline="always", error_model="numpy")
    def _closed_loop(p, fb, ref_p, t, x, v, j, dx, u, ddq, ddth, qd, dqd, ddqd):
        """dx/dt of the closed loop at (t, x) with the held learning input v[j]; also writes u."""
        n = v.shape[1]
        reference_at(ref_p, t, qd, dqd, ddqd)
        for i in range(n):
            u[i] = (fb[0, i] * (qd[i] - x[i]) + fb[1, i] * (qd[i] - x[2 * n + i]) + fb[2, i] * dqd[i]
                    - fb[3, i] * x[n + i] - fb[4, i] * x[3 * n + i] + v[j, i])
        plant_accel(p, x, u, ddq, ddth)
        for i in range(n):
            dx[i] = x[n + i]
            dx[n + i] = ddq[i]
            dx[2 * n + i] = x[3 * n + i]
            dx[3 * n + i] = ddth[i]


    @njit(inline="always", error_model="numpy")
    def _rk4_stages_2_to_4(p, fb, ref_p, t, x, v, j, dt, out, k1, k2, k3, k4, xs, u, ddq, ddth, qd, dqd, ddqd):
        """Stages 2–4 of the RK4 step from (t, x), given its first stage k1, with the held input v[j];
        writes x(t + dt) into ``out`` (which may be ``x`` itself: x is read only before the last loop)."""
        nx = x.shape[0]
        h2 = 0.5 * dt
        for m in range(nx):
            xs[m] = x[m] + h2 * k1[m]
        _closed_loop(p, fb, ref_p, t + h2, xs, v, j, k2, u, ddq, ddth, qd, dqd, ddqd)
        for m in range(nx):
            xs[m] = x[m] + h2 * k2[m]
        _closed_loop(p, fb, ref_p, t + h2, xs, v, j, k3, u, ddq, ddth, qd, dqd, ddqd)
        for m in range(nx):
            xs[m] = x[m] + dt * k3[m]
        _closed_loop(p, fb, ref_p, t + dt, xs, v, j, k4, u, ddq, ddth, qd, dqd, ddqd)
        for m in range(nx):
            out[m] = x[m] + dt / 6.0 * (k1[m] + 2.0 * k2[m] + 2.0 * k3[m] + k4[m])


    @cached
    def rk4_trial(p, fb, ref_p, x0, v, dt, q_bound, X, DDQ, U):
        """Simulate one trial; fill X (N, 4n), DDQ (N, n), U (N, n) in place.

        Parameters
        ----------
        p : ndarray
            Packed plant parameters.
        fb : ndarray, shape (5, n)
            Linear feedback gains (:class:`flexilc.sim.feedback.LinearFeedback`).
        ref_p : ndarray
            Packed reference parameters (:mod:`flexilc.reference.cosine`).
        x0 : ndarray, shape (4n,)
            Initial state.
        v : ndarray, shape (N, n)
            Learning input at the samples, N·m.
        dt : float
            Step, s.
        q_bound : float
            Admissible |q_i|, rad.

        Returns
        -------
        int
            −1 when every sample is finite and within the bound, else the first bad sample j.
        """
        N, n = v.shape
        nx = x0.shape[0]
        x = x0.copy()
        xs = np.empty(nx)
        k1 = np.empty(nx)
        k2 = np.empty(nx)
        k3 = np.empty(nx)
        k4 = np.empty(nx)
        u = np.empty(n)
        ddq = np.empty(n)
        ddth = np.empty(n)
        qd = np.empty(n)
        dqd = np.empty(n)
        ddqd = np.empty(n)
        for j in range(N):
            t = j * dt
            for m in range(nx):
                X[j, m] = x[m]
            _closed_loop(p, fb, ref_p, t, x, v, j, k1, u, ddq, ddth, qd, dqd, ddqd)
            bad = False
            for i in range(n):
                DDQ[j, i] = ddq[i]
                U[j, i] = u[i]
                if not (abs(x[i]) <= q_bound) or not np.isfinite(ddq[i]):
                    bad = True
            for m in range(nx):
                if not np.isfinite(x[m]):
                    bad = True
            if bad:
                return j
            if j == N - 1:
                break
            _rk4_stages_2_to_4(p, fb, ref_p, t, x, v, j, dt, x, k1, k2, k3, k4, xs, u, ddq, ddth, qd, dqd, ddqd)
        return -1


    @njit(inline="always", error_model="numpy")
    def _rk4_step(p, fb, ref_p, t, x, vj, dt, out, k1, k2, k3, k4, xs, u, ddq, ddth, qd, dqd, ddqd):
        """One RK4 step of the closed loop from (t, x) with held input vj (shape (1, n)); writes ``out``."""
        _closed_loop(p, fb, ref_p, t, x, vj, 0, k1, u, ddq, ddth, qd, dqd, ddqd)
        _rk4_stages_2_to_4(p, fb, ref_p, t, x, vj, 0, dt, out, k1, k2, k3, k4, xs, u, ddq, ddth, qd, dqd, ddqd)


    @cached
    def rk4_step_jacobians(p, fb, ref_p, X, v, dt, h, PHI, GAM):
        """Jacobians of the RK4 step map x_{j+1} = F_j(x_j, v_j) along a simulated trial.

        Central differences of :func:`_rk4_step` (the same step :func:`rk4_trial` takes), so the
        linear time-varying model δx_{j+1} = Φ_j δx_j + Γ_j δv_j is the exact first-order model of
        the simulated trial map, up to O(h²).

        Parameters
        ----------
        p, fb, ref_p : ndarray
            As in :func:`rk4_trial`.
        X : ndarray, shape (N, 4n)
            The trajectory to linearise along (states at the samples).
        v : ndarray, shape (N, n)
            The learning input of that trajectory, N·m.
        dt, h : float
            Step (s) and difference increment.
        PHI : ndarray, shape (N - 1, 4n, 4n)
            Filled with Φ_j = ∂F_j/∂x.
        GAM : ndarray, shape (N - 1, 4n, n)
            Filled with Γ_j = ∂F_j/∂v_j, per N·m.
        """
        N, n = v.shape
        nx = X.shape[1]
        k1, k2, k3, k4, xs = np.empty(nx), np.empty(nx), np.empty(nx), np.empty(nx), np.empty(nx)
        u, ddq, ddth, qd, dqd, ddqd = np.empty(n), np.empty(n), np.empty(n), np.empty(n), np.empty(n), np.empty(n)
        plus, minus, xp = np.empty(nx), np.empty(nx), np.empty(nx)
        vj = np.empty((1, n))
        for j in range(N - 1):
            t = j * dt
            for i in range(n):
                vj[0, i] = v[j, i]
            for c in range(nx):
                for m in range(nx):
                    xp[m] = X[j, m]
                xp[c] = X[j, c] + h
                _rk4_step(p, fb, ref_p, t, xp, vj, dt, plus, k1, k2, k3, k4, xs, u, ddq, ddth, qd, dqd, ddqd)
                xp[c] = X[j, c] - h
                _rk4_step(p, fb, ref_p, t, xp, vj, dt, minus, k1, k2, k3, k4, xs, u, ddq, ddth, qd, dqd, ddqd)
                for m in range(nx):
                    PHI[j, m, c] = (plus[m] - minus[m]) / (2.0 * h)
            for m in range(nx):
                xp[m] = X[j, m]
            for c in range(n):
                vj[0, c] = v[j, c] + h
                _rk4_step(p, fb, ref_p, t, xp, vj, dt, plus, k1, k2, k3, k4, xs, u, ddq, ddth, qd, dqd, ddqd)
                vj[0, c] = v[j, c] - h
                _rk4_step(p, fb, ref_p, t, xp, vj, dt, minus, k1, k2, k3, k4, xs, u, ddq, ddth, qd, dqd, ddqd)
                vj[0, c] = v[j, c]
                for m in range(nx):
                    GAM[j, m, c] = (plus[m] - minus[m]) / (2.0 * h)


    @cached
    def accel_jacobians(p, fb, ref_p, X, v, dt, h, DDQX, DDQV):
        """Jacobians of the measured link acceleration ddq_j = a(t_j, x_j, v_j) along a trial.

        Parameters
        ----------
        p, fb, ref_p, X, v, dt, h
            As in :func:`rk4_step_jacobians`.
        DDQX : ndarray, shape (N, n, 4n)
            Filled with ∂ddq_j/∂x_j.
        DDQV : ndarray, shape (N, n, n)
            Filled with ∂ddq_j/∂v_j (zero for the reduced elastic model, whose link does not feel u).
        """
        N, n = v.shape
        nx = X.shape[1]
        dx, u, ddq, ddth = np.empty(nx), np.empty(n), np.empty(n), np.empty(n)
        qd, dqd, ddqd = np.empty(n), np.empty(n), np.empty(n)
        plus, xp, vj = np.empty(n), np.empty(nx), np.empty((1, n))
        for j in range(N):
            t = j * dt
            for i in range(n):
                vj[0, i] = v[j, i]
            for m in range(nx):
                xp[m] = X[j, m]
            for c in range(nx + n):
                for sign in (1.0, -1.0):
                    if c < nx:
                        xp[c] = X[j, c] + sign * h
                    else:
                        vj[0, c - nx] = v[j, c - nx] + sign * h
                    _closed_loop(p, fb, ref_p, t, xp, vj, 0, dx, u, ddq, ddth, qd, dqd, ddqd)
                    if sign > 0:
                        for i in range(n):
                            plus[i] = ddq[i]
                    else:
                        for i in range(n):
                            if c < nx:
                                DDQX[j, i, c] = (plus[i] - ddq[i]) / (2.0 * h)
                            else:
                                DDQV[j, i, c - nx] = (plus[i] - ddq[i]) / (2.0 * h)
                if c < nx:
                    xp[c] = X[j, c]
                else:
                    vj[0, c - nx] = v[j, c - nx]

    return Kernels(rk4_trial=rk4_trial, rk4_step_jacobians=rk4_step_jacobians, accel_jacobians=accel_jacobians)


@njit_cached()
def ltv_forward(Phi, Gam, dv, out):
    """δx_{j+1} = Φ_j δx_j + Γ_j dv_j from δx_0 = 0; fills ``out`` (N, nx)."""
    N, nx = out.shape
    for m in range(nx):
        out[0, m] = 0.0
    for j in range(N - 1):
        for a in range(nx):
            s = 0.0
            for b in range(nx):
                s += Phi[j, a, b] * out[j, b]
            for c in range(dv.shape[1]):
                s += Gam[j, a, c] * dv[j, c]
            out[j + 1, a] = s


@njit_cached()
def ltv_adjoint(Phi, Gam, Cj, w, out):
    """Adjoint of y_j = C_j δx_j (δx from :func:`ltv_forward`): out_i = Γ_iᵀ λ_{i+1},
    λ_j = C_jᵀ w_j + Φ_jᵀ λ_{j+1}; ``Cj`` (N, m, nx), ``w`` (N, m), ``out`` (N, n)."""
    N, m = w.shape
    nx = Phi.shape[1]
    lam = np.zeros(nx)
    new = np.empty(nx)
    n = Gam.shape[2]
    for c in range(n):
        out[N - 1, c] = 0.0
    for j in range(N - 1, 0, -1):
        for a in range(nx):
            s = 0.0
            for r in range(m):
                s += Cj[j, r, a] * w[j, r]
            if j < N - 1:
                for b in range(nx):
                    s += Phi[j, b, a] * lam[b]
            new[a] = s
        for a in range(nx):
            lam[a] = new[a]
        for c in range(n):
            s = 0.0
            for a in range(nx):
                s += Gam[j - 1, a, c] * lam[a]
            out[j - 1, c] = s

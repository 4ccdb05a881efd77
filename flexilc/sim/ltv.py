"""The trial map linearised along a trajectory, as a linear time-varying (LTV) system.

Along a simulated trial (x_j, v_j), the RK4 step map linearises to

.. math::

    \\delta x_{j+1} = \\Phi_j\\,\\delta x_j + \\Gamma_j\\,\\delta v_j,\\qquad
    \\delta q_j = C\\,\\delta x_j,\\qquad \\delta x_0 = 0,

so the lifted trial map G = ∂q/∂v (N·n × N·n, strictly lower block-triangular, since q_j
depends on v_0 … v_{j−1}) is never formed: G and Gᵀ are applied by forward and backward (adjoint)
recursions in O(N) time and memory (the norm-optimal update's Riccati recursion is in
:mod:`flexilc.learners.riccati`). The Jacobians Φ_j, Γ_j come from kernels compiled around the
loop's plant and reference (:func:`jacobian_kernels`), as the trial kernel is.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from flexilc.errors import LearnerError
from flexilc.jit import njit_cached
from flexilc.sim.kernel import Stages, compiled_for
from flexilc.sim.trial import ClosedLoop, TrialResult


@dataclass(frozen=True)
class TrialModel:
    """LTV model of one trial on N samples with n inputs and nx states.

    Attributes
    ----------
    Phi : ndarray, shape (N − 1, nx, nx)
        Step Jacobians Φ_j = ∂x_{j+1}/∂x_j.
    Gamma : ndarray, shape (N − 1, nx, n)
        Input Jacobians Γ_j = ∂x_{j+1}/∂v_j, per N·m.
    C : ndarray, shape (n, nx)
        Output map δq = C δx (link angles).
    trajectory : TrialResult
        The trial it was linearised along.
    ddq_x, ddq_v : ndarray, shapes (N, n, nx) and (N, n, n), optional
        Jacobians of the measured link acceleration, δddq_j = ddq_x[j] δx_j + ddq_v[j] δv_j.
    """

    Phi: np.ndarray
    Gamma: np.ndarray
    C: np.ndarray
    trajectory: TrialResult
    ddq_x: np.ndarray | None = None
    ddq_v: np.ndarray | None = None

    @property
    def n_samples(self) -> int:
        return self.Phi.shape[0] + 1

    def state_change(self, dv: np.ndarray) -> np.ndarray:
        """δx (shape (N, nx)) caused by an input change dv (N·m, shape (N, n)), δx_0 = 0."""
        out = np.empty((self.n_samples, self.Phi.shape[1]))
        ltv_forward(self.Phi, self.Gamma, np.ascontiguousarray(dv, dtype=np.float64), out)
        return out

    def output_adjoint(self, C_j: np.ndarray, w: np.ndarray) -> np.ndarray:
        """Transpose of dv ↦ (C_j δx_j)_j for time-varying output maps ``C_j`` (N, m, nx) and
        ``w`` (N, m); returns shape (N, n)."""
        out = np.empty((self.n_samples, self.Gamma.shape[2]))
        ltv_adjoint(self.Phi, self.Gamma, np.ascontiguousarray(C_j), np.ascontiguousarray(w, dtype=np.float64), out)
        return out

    def apply(self, dv: np.ndarray) -> np.ndarray:
        """G·dv: the link-angle change (rad, shape (N, n)) caused by an input change dv (N·m, (N, n))."""
        return self.state_change(dv) @ self.C.T

    def adjoint(self, w: np.ndarray) -> np.ndarray:
        """Gᵀ·w by a backward pass, for w of shape (N, n) (per rad); returns shape (N, n) (per N·m)."""
        return self.output_adjoint(np.broadcast_to(self.C, (self.n_samples, *self.C.shape)), w)


def linearize_trial(loop: ClosedLoop, x0: np.ndarray, v: np.ndarray, h: float = 3e-4,
                    accelerations: bool = True) -> TrialModel:
    """Simulate ``loop`` from ``x0`` under ``v`` (N·m, (N, n)) and linearise the trial map along it;
    ``accelerations=False`` leaves out the measured link acceleration's Jacobians (``ddq_x``, ``ddq_v``: None),
    a fifth of the work, for a user of Φ and Γ alone (the model-based learners, whose error is e_q).

    Raises
    ------
    LearnerError
        If the trial leaves the admissible set (no trajectory to linearise along).
    """
    result = loop.simulate(x0, v)
    if not result.ok:
        raise LearnerError(f"the model's trial diverged at t = {loop.grid.t[result.bad_sample]:.4g} s; "
                           "no trajectory to linearise along")
    N, n = np.shape(v)
    nx = result.x.shape[1]
    Phi, Gamma = np.empty((N - 1, nx, nx)), np.empty((N - 1, nx, n))
    p, fb, ref_p = loop.kernel_args
    v, kernels = loop.kernel_input(v), jacobian_kernels(loop)
    kernels.rk4_step_jacobians(p, fb, ref_p, result.x, v, loop.grid.dt, h, Phi, Gamma)
    ddq_x = ddq_v = None
    if accelerations:
        ddq_x, ddq_v = np.empty((N, n, nx)), np.empty((N, n, n))
        kernels.accel_jacobians(p, fb, ref_p, result.x, v, loop.grid.dt, h, ddq_x, ddq_v)
    C = np.zeros((n, nx))
    C[:, :n] = np.eye(n)
    return TrialModel(Phi=Phi, Gamma=Gamma, C=C, trajectory=result, ddq_x=ddq_x, ddq_v=ddq_v)


@dataclass(frozen=True)
class JacobianKernels:
    """The compiled Jacobians of the trial map of one (plant, reference) pair: :func:`rk4_step_jacobians
    <_make_jacobians>` and :func:`accel_jacobians <_make_jacobians>` (their docstrings are in the factory)."""

    rk4_step_jacobians: object
    accel_jacobians: object


def jacobian_kernels(loop: ClosedLoop) -> JacobianKernels:
    """The compiled Jacobian kernels of ``loop``'s plant and reference classes (:func:`flexilc.sim.kernel.compiled_for`)."""
    return compiled_for(loop.plant, loop.reference, _make_jacobians)


def _make_jacobians(stages: Stages, cached) -> JacobianKernels:
    """The Jacobian kernels on ``stages``, compiled by ``cached``."""
    _closed_loop, _rk4_stages_2_to_4 = stages.closed_loop, stages.rk4_stages_2_to_4

    @cached  # a call, not inlined at its four sites: a quarter of the compile time, the same numbers; cached (and so
    # named) per plant and reference like the kernels that call it, whose machine code would otherwise share its symbol
    def _rk4_step(p, fb, ref_p, t, x, vj, dt, out, k1, k2, k3, k4, xs, u, ua, ddq, ddth, qd, dqd, ddqd):
        """One RK4 step of the closed loop from (t, x) with held input vj (shape (1, n)); writes ``out``."""
        _closed_loop(p, fb, ref_p, t, x, vj, 0, k1, u, ua, ddq, ddth, qd, dqd, ddqd)
        _rk4_stages_2_to_4(p, fb, ref_p, t, x, vj, 0, dt, out, k1, k2, k3, k4, xs, u, ua, ddq, ddth, qd, dqd, ddqd)

    @cached
    def rk4_step_jacobians(p, fb, ref_p, X, v, dt, h, PHI, GAM):
        """Jacobians of the RK4 step map x_{j+1} = F_j(x_j, v_j) along a simulated trial.

        Central differences of :func:`_rk4_step` (the step the trial kernel takes,
        :func:`flexilc.sim.kernel.trial_kernel`), so the linear time-varying model
        δx_{j+1} = Φ_j δx_j + Γ_j δv_j is the exact first-order model of the simulated trial map, up to O(h²),
        the drive's clip included (a torque held at its limit over the step does not respond: Γ_j = 0 there).

        Parameters
        ----------
        p, fb, ref_p : ndarray
            As in ``rk4_trial`` (:func:`flexilc.sim.kernel.trial_kernel`).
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
        u, ua, ddq, ddth = np.empty(n), np.empty(n), np.empty(n), np.empty(n)
        qd, dqd, ddqd = np.empty(n), np.empty(n), np.empty(n)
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
                _rk4_step(p, fb, ref_p, t, xp, vj, dt, plus, k1, k2, k3, k4, xs, u, ua, ddq, ddth, qd, dqd, ddqd)
                xp[c] = X[j, c] - h
                _rk4_step(p, fb, ref_p, t, xp, vj, dt, minus, k1, k2, k3, k4, xs, u, ua, ddq, ddth, qd, dqd, ddqd)
                for m in range(nx):
                    PHI[j, m, c] = (plus[m] - minus[m]) / (2.0 * h)
            for m in range(nx):
                xp[m] = X[j, m]
            for c in range(n):
                vj[0, c] = v[j, c] + h
                _rk4_step(p, fb, ref_p, t, xp, vj, dt, plus, k1, k2, k3, k4, xs, u, ua, ddq, ddth, qd, dqd, ddqd)
                vj[0, c] = v[j, c] - h
                _rk4_step(p, fb, ref_p, t, xp, vj, dt, minus, k1, k2, k3, k4, xs, u, ua, ddq, ddth, qd, dqd, ddqd)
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
        dx, u, ua, ddq, ddth = np.empty(nx), np.empty(n), np.empty(n), np.empty(n), np.empty(n)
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
                    _closed_loop(p, fb, ref_p, t, xp, vj, 0, dx, u, ua, ddq, ddth, qd, dqd, ddqd)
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

    return JacobianKernels(rk4_step_jacobians=rk4_step_jacobians, accel_jacobians=accel_jacobians)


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

"""The trial map linearised along a trajectory, as a linear time-varying (LTV) system.

Along a simulated trial (x_j, v_j), the RK4 step map linearises to

.. math::

    \\delta x_{j+1} = \\Phi_j\\,\\delta x_j + \\Gamma_j\\,\\delta v_j,\\qquad
    \\delta q_j = C\\,\\delta x_j,\\qquad \\delta x_0 = 0,

so the lifted trial map G = ∂q/∂v (N·n × N·n, strictly lower block-triangular, since q_j
depends on v_0 … v_{j−1}) is never formed: G, Gᵀ and the norm-optimal update are applied by
forward, backward (adjoint) and Riccati recursions in O(N) time and memory.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from flexilc.errors import LearnerError
from flexilc.sim.kernel import ltv_adjoint, ltv_forward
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

    def norm_optimal_step(self, e: np.ndarray, w_e: np.ndarray, w_dv: np.ndarray) -> np.ndarray:
        """The input change minimising ‖e − G·dv‖²_Wₑ + ‖dv‖²_Wᵥ (Amann, Owens and Rogers 1996).

        Equal to (GᵀWₑG + Wᵥ)⁻¹GᵀWₑe, computed by a backward Riccati recursion and a forward
        pass of the LTV model (an LQ tracking problem), never forming G.

        Parameters
        ----------
        e : ndarray, shape (N, n)
            The error to remove, rad.
        w_e : ndarray, shape (n,)
            Error weight per joint, 1/rad² (Wₑ = diag over samples).
        w_dv : ndarray, shape (n,)
            Input-change weight per joint, 1/(N·m)², > 0.

        Returns
        -------
        ndarray, shape (N, n)
            dv, N·m (zero at the last sample, which no error depends on).
        """
        N, nx = self.n_samples, self.Phi.shape[1]
        n = self.Gamma.shape[2]
        Q, R, C = np.diag(w_e), np.diag(w_dv), self.C
        CtQC = C.T @ Q @ C
        K = np.empty((N - 1, n, nx))
        kff = np.empty((N - 1, n))
        P = CtQC.copy()
        s = C.T @ Q @ e[N - 1]
        for j in range(N - 2, -1, -1):
            Phi, Gam = self.Phi[j], self.Gamma[j]
            PG = P @ Gam
            S = R + Gam.T @ PG
            K[j] = np.linalg.solve(S, PG.T @ Phi)
            kff[j] = np.linalg.solve(S, Gam.T @ s)
            closed = Phi - Gam @ K[j]
            s = C.T @ Q @ e[j] + closed.T @ s
            P = CtQC + Phi.T @ P @ closed
            P = 0.5 * (P + P.T)
        dv = np.zeros((N, n))
        x = np.zeros(nx)
        for j in range(N - 1):
            dv[j] = kff[j] - K[j] @ x
            x = self.Phi[j] @ x + self.Gamma[j] @ dv[j]
        return dv


def linearize_trial(loop: ClosedLoop, x0: np.ndarray, v: np.ndarray, h: float = 3e-4) -> TrialModel:
    """Simulate ``loop`` from ``x0`` under ``v`` (N·m, (N, n)) and linearise the trial map along it.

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
    v, kernels = loop.kernel_input(v), loop.kernels
    kernels.rk4_step_jacobians(p, fb, ref_p, result.x, v, loop.grid.dt, h, Phi, Gamma)
    ddq_x, ddq_v = np.empty((N, n, nx)), np.empty((N, n, n))
    kernels.accel_jacobians(p, fb, ref_p, result.x, v, loop.grid.dt, h, ddq_x, ddq_v)
    C = np.zeros((n, nx))
    C[:, :n] = np.eye(n)
    return TrialModel(Phi=Phi, Gamma=Gamma, C=C, trajectory=result, ddq_x=ddq_x, ddq_v=ddq_v)

"""The norm-optimal input change under actuator limits: a sparse QP on the linearised trial model.

On the LTV model of a trial (:class:`flexilc.sim.ltv.TrialModel`) the change Δv of the learning
input minimises the cost of :func:`flexilc.learners.riccati.norm_optimal_step` under the torque limits,

.. math::

    \\min_{\\Delta v,\\,\\delta x}\\ \\sum_{j=0}^{N-1} \\|e_j - C\\,\\delta x_j\\|^2_{W_e} + \\|\\Delta v_j\\|^2_{W_v}
    \\quad\\text{s.t.}\\quad \\delta x_0 = 0,\\ \\ \\delta x_{j+1} = \\Phi_j\\,\\delta x_j + \\Gamma_j\\,\\Delta v_j,
    \\ \\ -u_{max} \\le u_j + F\\,\\delta x_j + \\Delta v_j \\le u_{max},

where u_j is the commanded motor torque of the trial the model was linearised for and F = ∂u/∂x the
feedback's state gain (:func:`feedback_map`): u_j + F δx_j + Δv_j is the linearised commanded torque
of the next trial. With the torque change w_j = F δx_j + Δv_j as the unknown, the dynamics become
δx_{j+1} = (Φ_j − Γ_j F) δx_j + Γ_j w_j, the cost ‖e_j − Cδx_j‖²_{W_e} + ‖w_j − Fδx_j‖²_{W_v} and the
limits simple bounds on w_j: a box-constrained LQ problem, the sparse (banded) QP in (w, δx) with
the dynamics as equality constraints.

It is solved by a primal-dual active-set method (Hintermüller, Ito, Kunisch 2002): guess which
bounds hold, solve the LQ problem with those torques fixed at their limits by a Riccati recursion
(O(N·nx³), never the lifted N·n × N·n matrix), take the multipliers of the fixed ones from the
recursion's gradient, and update the guess until it repeats (should a guess come back, the update
turns one-sided: fix only the torques beyond a limit, else free those whose multiplier has the
wrong sign; measured on 60 random time-varying systems with both inputs limited, 5–28 iterations,
all settled; on the paper's arm 1–2 per trial). The first guess is the previous trial's active set
(the warm start), none in the first update: with no bound held the LQ problem is the unconstrained
Riccati step, so without active limits the result is that step. The answer is the exact KKT point
of the QP (no tolerance). :attr:`QPSolution.solved` is False when the guess has
not settled within ``max_iter`` iterations; the caller decides what to do then. The QP is always
feasible (Δv_j reaches sample j's torque with coefficient 1).

Why not OSQP or ProxSuite (measured on the paper's arm, T = 3 s, dt = 1 ms, 30 010 unknowns): OSQP
1.1 reached its iteration limit (20 000 iterations, 80–100 s) without meeting 1e-10, met 1e-3 in
25 iterations (0.6 s) at a cost 2000× the optimum, and neither 1e-4 nor 1e-5 in 4000 iterations
(25 s); ProxSuite 0.8 (sparse) returned nothing within 10 minutes. The trial map of an elastic arm
is too ill-conditioned (relative degree 4, w_dv/w_e = 1e-8) for their iterations; the Riccati
recursion solves each LQ subproblem exactly.

References
----------
M. Hintermüller, K. Ito, K. Kunisch, "The primal-dual active set strategy as a semismooth Newton
method", SIAM J. Optim. 13(3), 2002.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from flexilc.jit import njit_cached
from flexilc.sim.feedback import LinearFeedback
from flexilc.sim.ltv import TrialModel

#: Iterations of the active-set guess before the update counts as not solved.
MAX_ITER = 100


def feedback_map(feedback: LinearFeedback, nx: int) -> np.ndarray:
    """F = ∂u/∂x of the linear feedback (eq. 2), shape (n, nx): δu_j = F δx_j + δv_j.

    Taken from the law itself (:meth:`~flexilc.sim.feedback.LinearFeedback.torque`, the NumPy twin of
    the kernel's), which is affine in x, so F is exact; N·m/rad and N·m·s/rad.
    """
    n = feedback.gains.shape[1]
    zero = np.zeros(n)
    base = feedback.torque(np.zeros(nx), zero, zero, zero)
    return np.stack([feedback.torque(np.eye(nx)[c], zero, zero, zero) - base for c in range(nx)], axis=1)


@dataclass(frozen=True)
class QPSolution:
    """What one constrained update found.

    Attributes
    ----------
    dv : ndarray, shape (N, n)
        The input change, N·m (the last iterate when not ``solved``).
    solved : bool
        Whether the active set settled (then ``dv`` is the QP's exact solution).
    status : str
        ``solved`` or why not.
    iterations : int
        Active-set iterations (Riccati solves).
    active : int
        Samples × joints held at a limit.
    """

    dv: np.ndarray
    solved: bool
    status: str
    iterations: int
    active: int


@dataclass
class TorqueQP:
    """The QP of the module docstring, warm-started across trials with the previous trial's active set
    (the limits that bind move little from one trial to the next).

    Parameters
    ----------
    w_e : ndarray, shape (n,)
        Error weight per joint, 1/rad².
    w_dv : ndarray, shape (n,)
        Input-change weight per joint, 1/(N·m)², > 0.
    F : ndarray, shape (n, nx)
        The feedback's state gain, :func:`feedback_map`.
    u_max : ndarray, shape (n,)
        Torque limit per joint, N·m (np.inf: none).
    max_iter : int
        Active-set iterations before giving up (:data:`MAX_ITER`).
    """

    w_e: np.ndarray
    w_dv: np.ndarray
    F: np.ndarray
    u_max: np.ndarray
    max_iter: int = MAX_ITER
    _warm: np.ndarray | None = field(default=None, init=False, repr=False)

    def solve(self, model: TrialModel, e: np.ndarray, u: np.ndarray) -> QPSolution:
        """The constrained input change for the error ``e`` (rad, (N, n)) on ``model``, whose trial
        commanded the torque ``u`` (N·m, (N, n)); returns a :class:`QPSolution`."""
        N, nx, n = model.n_samples, model.Phi.shape[1], model.Gamma.shape[2]
        F, We, Wv = self.F, np.diag(self.w_e), np.diag(self.w_dv)
        A = np.zeros((N, nx, nx))
        B = np.zeros((N, nx, n))
        A[:-1] = model.Phi - model.Gamma @ F
        B[:-1] = model.Gamma
        Qx = model.C.T @ We @ model.C + F.T @ Wv @ F
        S = -Wv @ F
        qx = -(e * self.w_e) @ model.C
        lo, hi = -self.u_max - u, self.u_max - u  # bounds on w, ±inf on an unlimited joint
        state = np.zeros((N, n), dtype=np.int64)  # −1 at the lower bound, +1 at the upper, 0 free
        if self._warm is not None and self._warm.shape == state.shape:
            state[:] = self._warm
        w, x, g = np.empty((N, n)), np.empty((N, nx)), np.empty((N, n))
        Quu = np.empty((N, n, n))
        seen: set[bytes] = set()
        twice: set[bytes] = set()
        for it in range(1, self.max_iter + 1):
            fixed = np.where(state > 0, hi, np.where(state < 0, lo, 0.0))
            box_lq(A, B, Qx, S, Wv, qx, state, fixed, w, x, g, Quu)
            if not (np.all(np.isfinite(w)) and np.all(np.isfinite(g))):
                return QPSolution(dv=w - x @ F.T, solved=False, status="non-finite Riccati solve", iterations=it,
                                  active=int(np.count_nonzero(state)))
            mult = -g  # ∇f + μ = 0: μ > 0 pushes down from the upper bound, μ < 0 up from the lower
            c = 1.0 / np.diagonal(Quu, axis1=1, axis2=2)  # N·m per unit of μ, so w + cμ is a torque
            trial = w + c * mult
            new = np.where(trial > hi, 1, np.where(trial < lo, -1, 0))
            if np.array_equal(new, state):
                self._warm = state.copy()
                return QPSolution(dv=w - x @ F.T, solved=True, status="solved", iterations=it,
                                  active=int(np.count_nonzero(state)))
            if new.tobytes() in seen:  # a cycle: change the guess one way only
                new = cautious_change(state, w, mult, lo, hi, one=new.tobytes() in twice)
                twice.add(new.tobytes())
            seen.add(state.tobytes())
            state = new
        return QPSolution(dv=w - x @ F.T, solved=False, status=f"the active set did not settle in {self.max_iter} iterations",
                          iterations=self.max_iter, active=int(np.count_nonzero(state)))


def cautious_change(state: np.ndarray, w: np.ndarray, mult: np.ndarray, lo: np.ndarray, hi: np.ndarray,
                    one: bool) -> np.ndarray:
    """The next guess when the active-set update cycles: fix the free torques beyond a limit at it
    (only those), or, with none beyond, free the fixed torques whose multiplier has the wrong sign
    (``one``: only the worst of them; ``state`` ±1/0, ``w`` the torque change and ``mult`` the
    multipliers, (N, n))."""
    new = state.copy()
    beyond = (state == 0) & ((w > hi) | (w < lo))
    if beyond.any():
        new[beyond] = np.where(w > hi, 1, -1)[beyond]
        return new
    wrong = np.where(state != 0, -state * mult, 0.0)  # > 0 where the limit pulls instead of pushing
    if one:
        new.flat[int(np.argmax(wrong))] = 0
    else:
        new[wrong > 0] = 0
    return new


@njit_cached()
def box_lq(A, B, Qx, S, R, qx, state, fixed, w, x, g, Quu):
    """The LQ problem min Σ_j ½xᵀQx x + wᵀS x + ½wᵀR w + qx_jᵀx (×2 the module's cost) subject to
    x_{j+1} = A_j x_j + B_j w_j, x_0 = 0, with w_j[i] fixed at ``fixed[j, i]`` where ``state[j, i] ≠ 0``.

    A backward Riccati recursion for the affine policy w_j = K_j x_j + k_j (free components optimal,
    fixed ones at their values) and the value function ½xᵀP x + pᵀx it gives, then a forward pass.

    Parameters
    ----------
    A, B : ndarray, shapes (N, nx, nx), (N, nx, n)
        Dynamics per stage (the last stage's are zero: no state after it).
    Qx, S, R : ndarray, shapes (nx, nx), (n, nx), (n, n)
        Stage weights.
    qx : ndarray, shape (N, nx)
        Linear state weight per stage.
    state : ndarray of int, shape (N, n)
        0 free, ±1 fixed.
    fixed : ndarray, shape (N, n)
        The values of the fixed components.
    w, x, g : ndarray, shapes (N, n), (N, nx), (N, n)
        Filled with the solution and the cost's gradient with respect to w_j (zero on free components).
    Quu : ndarray, shape (N, n, n)
        Filled with the stage Hessians in w (R + BᵀP B).
    """
    N, nx, n = B.shape
    K = np.zeros((N, n, nx))
    k = np.zeros((N, n))
    Qux = np.zeros((N, n, nx))
    qu = np.zeros((N, n))
    P = np.zeros((nx, nx))
    p = np.zeros(nx)
    M = np.zeros((n, n))
    rhs = np.zeros((n, nx + 1))
    for j in range(N - 1, -1, -1):
        Aj, Bj = A[j], B[j]
        PA = P @ Aj
        PB = P @ Bj
        Qxx = Qx + Aj.T @ PA
        Qux[j] = S + Bj.T @ PA
        Quu[j] = R + Bj.T @ PB
        qxj = qx[j] + Aj.T @ p
        qu[j] = Bj.T @ p
        for i in range(n):
            if state[j, i] != 0:
                for c in range(n):
                    M[i, c] = 0.0
                M[i, i] = 1.0
                for c in range(nx):
                    rhs[i, c] = 0.0
                rhs[i, nx] = fixed[j, i]
            else:
                for c in range(n):
                    M[i, c] = Quu[j, i, c]
                for c in range(nx):
                    rhs[i, c] = -Qux[j, i, c]
                rhs[i, nx] = -qu[j, i]
        sol = np.linalg.solve(M, rhs)
        K[j] = sol[:, :nx]
        k[j] = sol[:, nx]
        KtQuu = K[j].T @ Quu[j]
        P = Qxx + K[j].T @ Qux[j] + Qux[j].T @ K[j] + KtQuu @ K[j]
        P = 0.5 * (P + P.T)
        p = qxj + K[j].T @ qu[j] + Qux[j].T @ k[j] + KtQuu @ k[j]
    xj = np.zeros(nx)
    for j in range(N):
        x[j] = xj
        w[j] = K[j] @ xj + k[j]
        g[j] = Quu[j] @ w[j] + Qux[j] @ xj + qu[j]
        for i in range(n):
            if state[j, i] == 0:
                g[j, i] = 0.0
        xj = A[j] @ xj + B[j] @ w[j]

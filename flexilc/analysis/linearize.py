"""Linearisation of the closed loop at a configuration, and its frequency response.

At a link configuration q*, the arm is held at rest under gravity (th* = q* + K⁻¹g(q*))
with the feedback's reference frozen at q_d = q*, dq_d = 0. The closed-loop dynamics
dx/dt = f(x, v) are differentiated there by central differences of the compiled plant:
δẋ = A δx + B δv. The link-angle response is G_q(s) = C_q (sI − A)⁻¹ B; velocity and
acceleration responses are s·G_q and s²·G_q.
"""

from __future__ import annotations

import numpy as np

from flexilc.sim import ClosedLoop


def closed_loop_rhs(loop: ClosedLoop, x: np.ndarray, v: np.ndarray, qd: np.ndarray, dqd: np.ndarray) -> np.ndarray:
    """dx/dt of the closed loop with the reference frozen at (qd, dqd); shape (4n,)."""
    n = loop.n_joints
    u = loop.feedback.torque(x, qd, dqd, v)
    ddq, ddth = np.empty(n), np.empty(n)
    type(loop.plant).accel(loop.plant.kernel_params(), np.ascontiguousarray(x, float), u, ddq, ddth)
    return np.concatenate([x[n:2 * n], ddq, x[3 * n:], ddth])


def linearize_at_rest(loop: ClosedLoop, q_star: np.ndarray, h: float = 1e-6) -> tuple[np.ndarray, np.ndarray]:
    """(A, B) of the closed loop at rest at q* (rad, shape (n,)); shapes (4n, 4n) and (4n, n)."""
    n = loop.n_joints
    x0 = loop.plant.rest_state(np.asarray(q_star, float))
    qd, dqd, v0 = x0[:n], np.zeros(n), np.zeros(n)
    A = np.empty((4 * n, 4 * n))
    for i in range(4 * n):
        d = np.zeros(4 * n)
        d[i] = h
        A[:, i] = (closed_loop_rhs(loop, x0 + d, v0, qd, dqd) - closed_loop_rhs(loop, x0 - d, v0, qd, dqd)) / (2 * h)
    B = np.empty((4 * n, n))
    for i in range(n):
        d = np.zeros(n)
        d[i] = h
        B[:, i] = (closed_loop_rhs(loop, x0, v0 + d, qd, dqd) - closed_loop_rhs(loop, x0, v0 - d, qd, dqd)) / (2 * h)
    return A, B


def link_response(A: np.ndarray, B: np.ndarray, omega: np.ndarray) -> np.ndarray:
    """G_q(jω) from v (N·m) to q (rad) at frequencies ω (rad/s); shape (len(ω), n, n)."""
    n = B.shape[1]
    C = np.zeros((n, A.shape[0]))
    C[:, :n] = np.eye(n)
    eye = np.eye(A.shape[0])
    return np.stack([C @ np.linalg.solve(1j * w * eye - A, B) for w in np.atleast_1d(omega)])

"""A trial of the paper's two-link loop integrated without flexilc's kernels: scipy's DOP853 on the
plant's NumPy model terms and the feedback's NumPy torque."""

import numpy as np
from scipy.integrate import solve_ivp


def two_link_trial(loop, t: np.ndarray, desired) -> np.ndarray:
    """The state (len(t), 8) of ``loop`` (a :class:`~flexilc.plant.TwoLinkElastic` under its feedback,
    v = 0, its drives clipping the torque at ±``plant.u_max``) at the times ``t`` from ``loop.initial_state()``,
    with ``desired(t) -> (q_d, dq_d)`` (each (2,)) as the reference; rtol 1e-11."""
    plant, fb = loop.plant, loop.feedback
    K, J, u_max = np.array(plant.K), np.array(plant.J), np.array(plant.u_max)

    def rhs(time, x):
        q, dq, th, dth = x[:2], x[2:4], x[4:6], x[6:]
        qd, dqd = desired(time)
        u = np.clip(fb.torque(x, qd, dqd, np.zeros(2)), -u_max, u_max)
        ddq = np.linalg.solve(plant.mass_matrix(q), -plant.coriolis(q, dq) - plant.gravity(q) - K * (q - th))
        return np.concatenate([dq, ddq, dth, (u + K * (q - th)) / J])

    sol = solve_ivp(rhs, (0, t[-1]), loop.initial_state(), method="DOP853", t_eval=t, rtol=1e-11, atol=1e-12)
    return sol.y.T

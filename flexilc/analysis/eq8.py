"""The paper's sufficient condition, eq. 8 (with eq. 9), along the desired trajectory.

    S = Σ_i ‖A_i − B_i (D⁻¹(q) E)_ch‖_∞ < 1,      Σ_i A_i = I

D(q) = blockdiag(I, M(q), I, J) for the reduced model (R = 0) and E selects the motor
torque, so D⁻¹(q)E is the instantaneous effect of the input on ẋ = (dq, ddq, dth, ddth).
``(·)_ch`` is that effect on the error channel the learner really uses: ε = w_q e_q +
w_dq e_dq + w_ddq e_ddq responds instantaneously only through rows of ẋ, and with R = 0
none of q, dq, ddq does; the channel's D⁻¹E is zero, and S = Σ_i ‖A_i‖_∞ ≥ ‖Σ A_i‖ = 1
whenever eq. 9 holds. For comparison the same sum is reported for the rotor-acceleration
channel ε = ddth_d − ddth (the one the paper's proof differentiates), where D⁻¹E = J⁻¹.
"""

from __future__ import annotations

import numpy as np

from flexilc.analysis.convergence import recursion_blocks
from flexilc.learners import HigherOrderILC
from flexilc.sim import ClosedLoop


def d_inv_e(loop: ClosedLoop, q: np.ndarray) -> np.ndarray:
    """D⁻¹(q)E of eq. 5 for the reduced model; shape (4n, n), rows ordered as ẋ = (dq, ddq, dth, ddth)."""
    n = loop.n_joints
    D = np.zeros((4 * n, 4 * n))
    D[:n, :n] = np.eye(n)
    D[n:2 * n, n:2 * n] = loop.plant.mass_matrix(q)
    D[2 * n:3 * n, 2 * n:3 * n] = np.eye(n)
    D[3 * n:, 3 * n:] = np.diag(loop.plant.J)
    E = np.zeros((4 * n, n))
    E[3 * n:] = np.eye(n)
    return np.linalg.solve(D, E)


def channel_feedthrough(learner: HigherOrderILC, DinvE: np.ndarray, n: int) -> np.ndarray:
    """(D⁻¹E)_ch: the instantaneous effect of v on the measured channel w·(q, dq, ddq), n × n.

    q is not a row of ẋ; dq is rows 0..n of ẋ and ddq rows n..2n."""
    _, w_dq, w_ddq = learner.error.weights
    return w_dq * DinvE[:n] + w_ddq * DinvE[n:2 * n]


def _sum_of_inf_norms(blocks: list[np.ndarray]) -> float:
    """Σ_i ‖blocks_i‖_∞ (max absolute row sum)."""
    return float(sum(np.abs(b).sum(axis=1).max() for b in blocks))


def eq8_sums(loop: ClosedLoop, learner: HigherOrderILC, samples: int = 61) -> dict:
    """Worst S over the desired trajectory for the learner's channel and for the rotor channel."""
    n = loop.n_joints
    t = np.linspace(0.0, loop.grid.T, samples)
    qd = loop.reference.sample(t)[0]
    learner_S, rotor_S = [], []
    for q in qd:
        DinvE = d_inv_e(loop, q)
        F = channel_feedthrough(learner, DinvE, n)
        learner_S.append(_sum_of_inf_norms(recursion_blocks(learner, F)))
        rotor_S.append(_sum_of_inf_norms(recursion_blocks(learner, DinvE[3 * n:])))
    worst = int(np.argmax(learner_S))
    return {"value": float(learner_S[worst]), "holds": bool(learner_S[worst] < 1.0), "t_worst": float(t[worst]),
            "eq9_residual": learner.eq9_residual.tolist(),
            "rotor_channel_value": float(max(rotor_S)), "rotor_channel_holds": bool(max(rotor_S) < 1.0)}

"""The LTV lifted channel against finite differences of the nonlinear trial map."""

import numpy as np
import pytest

from flexilc.analysis.lifted import LiftedModel, OneTrialMaps, lifted_model
from flexilc.learners.higher_order import shift_lead
from tests.helpers.experiments import setup_for
from tests.helpers.groups import PAPER_ARM_JACOBIANS


def finite_difference_H(loop, learner, x0, v, h=1e-2):
    """Dense H = ∂ε/∂v and G_q by central differences through the simulator (the old, slow way)."""
    N, n = v.shape
    w_q, w_dq, w_ddq = learner.error.weights
    H, G = np.empty((N * n, N * n)), np.empty((N * n, N * n))
    for j in range(N):
        for i in range(n):
            vp, vm = v.copy(), v.copy()
            vp[j, i] += h
            vm[j, i] -= h
            p, m = loop.simulate(x0, vp), loop.simulate(x0, vm)
            dq, ddq_rate, dddq = ((a - b) / (2 * h) for a, b in ((p.x[:, :n], m.x[:, :n]),
                                                                 (p.x[:, n:2 * n], m.x[:, n:2 * n]), (p.ddq, m.ddq)))
            G[:, j * n + i] = dq.ravel()
            H[:, j * n + i] = shift_lead(w_q * dq + w_dq * ddq_rate + w_ddq * dddq, learner.lead).ravel()
    return LiftedModel(G_q=G, H=H, n=n)


@PAPER_ARM_JACOBIANS
@pytest.mark.parametrize("learner", ["third_order", "pd_q_first"])
def test_ltv_channel_equals_finite_differences(learner):
    s = setup_for(f"learner={learner}", "sim.T=0.25", "learner.lead=20")
    loop = s.nominal
    N = loop.grid.n_samples
    x0, v = loop.initial_state(), np.zeros((N, 2))
    ltv, fd = lifted_model(loop, s.learner, x0, v), finite_difference_H(loop, s.learner, x0, v)
    eye = np.eye(N * 2)
    H = np.stack([ltv.H_mv(c) for c in eye], axis=1)
    Ht = np.stack([ltv.H_rmv(c) for c in eye], axis=1)
    G = np.stack([ltv.Gq_mv(c) for c in eye], axis=1)
    scale = np.abs(fd.H).max()
    assert np.abs(H - fd.H).max() < 2e-6 * scale  # the FD reference itself is good to about 1e-7
    assert np.abs(Ht - H.T).max() < 1e-12 * scale  # the adjoint pass is the transpose
    assert np.abs(G - fd.G_q).max() < 1e-5 * np.abs(fd.G_q).max()
    maps_ltv, maps_fd = OneTrialMaps(s.learner, ltv), OneTrialMaps(s.learner, fd)
    x = np.random.default_rng(0).normal(size=N * 2)
    expected = maps_fd.apply_t(0, x)
    assert np.abs(maps_ltv.apply_t(0, x) - expected).max() < 1e-5 * np.abs(expected).max()

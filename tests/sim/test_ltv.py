"""The LTV trial model: recursions against the dense lifted matrices, and against the simulator."""

from dataclasses import replace

import numpy as np

from flexilc.sim.ltv import linearize_trial
from tests.helpers.experiments import setup_for
from tests.helpers.groups import PAPER_ARM_JACOBIANS
from tests.helpers.lti import dense_G, lti_model


def test_forward_and_adjoint_passes_are_G_and_its_transpose(rng):
    m = lti_model(rng)
    G = dense_G(m)
    dv, w = rng.normal(size=(40, 2)), rng.normal(size=(40, 2))
    np.testing.assert_allclose(m.apply(dv).ravel(), G @ dv.ravel(), atol=1e-12)
    np.testing.assert_allclose(m.adjoint(w).ravel(), G.T @ w.ravel(), atol=1e-12)
    assert np.all(G[:2] == 0) and np.allclose(np.triu(G, 1), 0)  # strictly causal (no feedthrough)


@PAPER_ARM_JACOBIANS
def test_linearisation_predicts_the_simulated_change():
    loop = setup_for().nominal
    N = loop.grid.n_samples
    x0, v = loop.initial_state(), np.zeros((N, 2))
    m = linearize_trial(loop, x0, v)
    dv = np.outer(np.sin(np.linspace(0, 3, N)), [0.5, -0.3])
    actual = loop.simulate(x0, v + dv).x[:, :2] - m.trajectory.x[:, :2]
    predicted = m.apply(dv)
    assert np.abs(actual - predicted).max() < 1e-3 * np.abs(actual).max()


@PAPER_ARM_JACOBIANS
def test_a_torque_held_at_its_limit_does_not_respond_to_the_input():
    """Through the drive's clip: Γ_j = 0 on the steps where the commanded torque is beyond 2 u_max at both
    ends (every RK4 stage saturated, by more than the difference increment), and ∂x/∂v ≠ 0 where it is within."""
    base = setup_for("sim.T=0.5").nominal
    loop = replace(base, plant=replace(base.plant, u_max=(0.5, 0.5)))
    N = loop.grid.n_samples
    m = linearize_trial(loop, loop.initial_state(), np.zeros((N, 2)))
    u = np.abs(m.trajectory.u)
    held = (u[:-1] > 2 * loop.u_max) & (u[1:] > 2 * loop.u_max)
    free = (u[:-1] < 0.5 * loop.u_max) & (u[1:] < 0.5 * loop.u_max)
    assert held.sum(axis=0).min() > 100 and free.sum(axis=0).min() > 5
    for i in range(2):
        assert np.all(m.Gamma[held[:, i], :, i] == 0)
        assert np.all(np.abs(m.Gamma[free[:, i], 6 + i, i]) > 0.5 * loop.grid.dt / loop.plant.J[i])


@PAPER_ARM_JACOBIANS
def test_without_the_accelerations_the_step_jacobians_are_the_same():
    """``accelerations=False`` (the model-based learners' linearisation) leaves out ddq_x, ddq_v and nothing else."""
    loop = setup_for("sim.T=0.5").nominal
    v = np.outer(np.linspace(0, 1, loop.grid.n_samples), [0.2, -0.1])
    full, bare = linearize_trial(loop, loop.initial_state(), v), linearize_trial(loop, loop.initial_state(), v,
                                                                                 accelerations=False)
    assert full.ddq_x.shape == (loop.grid.n_samples, 2, 8) and np.abs(full.ddq_x).max() > 0
    assert bare.ddq_x is None and bare.ddq_v is None
    np.testing.assert_array_equal(bare.Phi, full.Phi)
    np.testing.assert_array_equal(bare.Gamma, full.Gamma)


_PAPER_ARM_PHI = """
import hashlib, sys, numpy as np
from flexilc.experiment.experiment import Experiment
from flexilc.sim.ltv import linearize_trial
if sys.argv[1] == "chain first":
    Experiment.from_overrides("plant=planar_chain", "learner=gradient", "trials=2", "sim.T=0.2").run()
loop = Experiment.from_overrides("sim.T=0.2").nominal
m = linearize_trial(loop, loop.initial_state(), np.zeros((loop.grid.n_samples, 2)))
print(hashlib.sha256(m.Phi.tobytes() + m.Gamma.tobytes()).hexdigest())
"""


@PAPER_ARM_JACOBIANS
def test_the_paper_arms_jacobians_do_not_depend_on_the_kernels_loaded_before():
    """A factory's kernels for two plants are named apart in their machine code: in a process that ran a model-based
    learner on the planar chain first, the paper arm's Φ and Γ are bit for bit those of a process that did not
    (they were the chain's RK4 step's, Φ = I and Γ = 0, when both kernels' helper carried one symbol)."""
    import subprocess
    import sys
    alone, after = (subprocess.run([sys.executable, "-c", _PAPER_ARM_PHI, order], capture_output=True, text=True,
                                   check=True).stdout for order in ("alone", "chain first"))
    assert len(alone.strip()) == 64 and after == alone

"""The planar chain's kernel against the generic chain's, Pinocchio and the paper's closed form."""

from dataclasses import fields, replace

import numpy as np
import pytest

pin = pytest.importorskip("pinocchio", reason="the urdf extra (pip install -e '.[urdf]') is not installed")

from flexilc.errors import ConfigError  # noqa: E402
from flexilc.experiment.experiment import Experiment  # noqa: E402
from flexilc.plant import ElasticChain, TwoLinkElastic, planar_chain  # noqa: E402
from flexilc.plant.chain import STACK_JOINTS  # noqa: E402
from flexilc.plant.planar_kernel import PlanarElasticChain  # noqa: E402
from tests.plant.test_chain import pinocchio_model  # noqa: E402


def generic(chain):
    """The same arm as a plain :class:`ElasticChain`, simulated by the generic 3-D kernel."""
    return ElasticChain(**{f.name: getattr(chain, f.name) for f in fields(ElasticChain) if f.init})


def random_planar(rng, n):
    """An n-link planar arm with random masses, lengths, centres of mass, inertias, rotors, springs and friction."""
    def draw(low, high):
        return rng.uniform(low, high, n).tolist()
    return planar_chain(n, m=draw(0.2, 3.0), L=draw(0.2, 1.2), lc=draw(0.0, 1.2), I=draw(0.0, 0.1), g=9.81,
                        J=draw(0.1, 5.0), K=draw(500, 5e3), F1=draw(0.0, 0.5), Fm=draw(0.0, 0.5))


def accel(chain, x, u):
    n = chain.n_joints
    ddq, ddth = np.empty(n), np.empty(n)
    chain.accel(chain.kernel_params(), x, u, ddq, ddth)
    return ddq, ddth


@pytest.mark.parametrize("n", [1, 2, 3, 5, STACK_JOINTS + 3])
def test_planar_accelerations_are_the_generic_chains_and_pinocchio_aba(n, rng):
    """Random masses, lengths, centres of mass and inertias; 100 random states each: ddq equal to the generic
    chain's kernel and to pin.aba (joint torque K(θ − q) − F1 dq) to 1e-10, ddth equal bit for bit. The
    longest chain's work array is on the heap."""
    chain = random_planar(rng, n)
    assert type(chain) is PlanarElasticChain
    other = generic(chain)
    model = pinocchio_model(chain)
    data = model.createData()
    K, F1 = np.asarray(chain.K), np.asarray(chain.F1)
    worst_chain = worst_pin = 0.0
    for _ in range(100):
        q, dq = rng.uniform(-np.pi, np.pi, n), rng.uniform(-3, 3, n)
        th = q + rng.uniform(-0.02, 0.02, n)
        x, u = np.concatenate([q, dq, th, rng.uniform(-3, 3, n)]), rng.uniform(-20, 20, n)
        ddq, ddth = accel(chain, x, u)
        ddq_generic, ddth_generic = accel(other, x, u)
        expected = pin.aba(model, data, q, dq, K * (th - q) - F1 * dq)
        scale = max(1.0, np.abs(expected).max())
        worst_chain = max(worst_chain, np.abs(ddq - ddq_generic).max() / scale)
        worst_pin = max(worst_pin, np.abs(ddq - expected).max() / scale)
        assert np.array_equal(ddth, ddth_generic)
    assert worst_chain <= 1e-10 and worst_pin <= 1e-10
    assert worst_chain > 0.0 or n == 1, "a different algorithm: the two kernels agree to rounding, not bit for bit"


def test_the_planar_kernel_is_the_papers_closed_form_for_two_links(rng):
    paper, chain = TwoLinkElastic(), planar_chain(2, m=[0.5, 0.5], L=[1.0, 0.8], J=5.0, K=1000.0)
    for _ in range(100):
        x, u = rng.uniform(-3, 3, 8), rng.uniform(-50, 50, 2)
        a = [np.empty(2) for _ in range(4)]
        paper.accel(paper.kernel_params(), x, u, a[0], a[1])
        ddq, ddth = accel(chain, x, u)
        assert np.max(np.abs(ddq - a[0])) <= 1e-12 * max(1.0, np.abs(a[0]).max())
        assert np.array_equal(ddth, a[1])


def test_a_trial_of_the_planar_arm_is_the_generic_chains_to_1e_9_rad():
    """The planar_chain3 preset's trial (its feedback, reference and grid) from its initial state with v = 0: the
    states of the two kernels differ by rounding only."""
    planar = Experiment.from_overrides("experiment=planar_chain3").nominal
    results = []
    for loop in (planar, replace(planar, plant=generic(planar.plant))):
        results.append(loop.simulate(loop.initial_state(), np.zeros((loop.grid.n_samples, loop.n_joints))))
    assert results[0].ok and results[1].ok
    assert np.ptp(results[0].x[:, 0]) > 0.5, "the arm must move for the test to mean anything"
    assert np.abs(results[0].x[:, :3] - results[1].x[:, :3]).max() <= 1e-9


def test_inf_and_nan_reach_the_accelerations(rng):
    """The driver's divergence check needs them: a NaN or an infinite state gives non-finite ddq."""
    chain = random_planar(rng, 3)
    for bad in (np.nan, np.inf):
        x = rng.uniform(-1, 1, 12)
        x[4] = bad
        ddq, _ = accel(chain, x, np.zeros(3))
        assert not np.all(np.isfinite(ddq))


def test_scaling_keeps_the_planar_kernel_and_a_non_planar_chain_is_refused(rng):
    chain = random_planar(rng, 3)
    heavier = chain.scaled({"m2": 1.5, "K": 2.0})
    assert type(heavier) is PlanarElasticChain and heavier.mass[1] == 1.5 * chain.mass[1]
    x, u = rng.uniform(-1, 1, 12), rng.uniform(-5, 5, 3)
    np.testing.assert_allclose(accel(heavier, x, u)[0], accel(generic(heavier), x, u)[0], rtol=1e-12, atol=1e-12)
    axis = chain.axis.copy()
    axis[1] = [0.0, 1.0, 0.0]
    with pytest.raises(ConfigError, match="^plant planar_chain: a planar chain needs every joint axis along z, no "
                                          "placement rotation and gravity in the x-y plane$"):
        replace(chain, axis=axis)

import numpy as np
import pytest

from flexilc.errors import ConfigError
from flexilc.plant import TwoLinkElastic
from flexilc.plant.two_link import accel
from flexilc.reference.cosine import CosineReference
from flexilc.sim import ClosedLoop, TimeGrid
from flexilc.sim.feedback import LinearFeedback


def test_energy_is_conserved_without_input_and_friction():
    """u = 0, F1 = Fm = 0: total energy drifts by less than 1e-8 (relative) over 3 s at dt = 1e-4."""
    plant = TwoLinkElastic()
    no_feedback = LinearFeedback(gains=np.zeros((5, 2)), name="none")
    loop = ClosedLoop(plant, no_feedback, CosineReference(), TimeGrid(dt=1e-4, T=3.0))
    # start away from rest so that links, springs and rotors all exchange energy
    x0 = np.array([-1.2, 2.5, 0.5, -0.8, -1.0, 2.4, 0.0, 0.3])
    res = loop.simulate(x0, np.zeros((loop.grid.n_samples, 2)))
    assert res.ok
    E = plant.energy(res.x)
    assert np.ptp(res.x[:, 0]) > 0.5, "the arm must actually move for the test to mean anything"
    assert np.max(np.abs(E - E[0])) / abs(E[0]) < 1e-8


def test_friction_dissipates_energy():
    plant = TwoLinkElastic(F1=(0.5, 0.5), Fm=(0.5, 0.5))
    loop = ClosedLoop(plant, LinearFeedback(np.zeros((5, 2)), "none"), CosineReference(), TimeGrid(dt=1e-3, T=3.0))
    res = loop.simulate(np.array([-1.2, 2.5, 0.5, -0.8, -1.0, 2.4, 0.0, 0.3]), np.zeros((3001, 2)))
    E = plant.energy(res.x)
    assert np.all(np.diff(E) < 1e-9) and E[-1] < E[0] - 0.1


def test_compiled_accel_satisfies_the_equations_of_motion(rng):
    plant = TwoLinkElastic()
    p = plant.kernel_params()
    for _ in range(20):
        x = rng.uniform(-3, 3, 8)
        u = rng.uniform(-50, 50, 2)
        ddq, ddth = np.empty(2), np.empty(2)
        accel(p, x, u, ddq, ddth)
        q, dq, th = x[:2], x[2:4], x[4:6]
        K, J = np.array(plant.K), np.array(plant.J)
        links = plant.mass_matrix(q) @ ddq + plant.coriolis(q, dq) + plant.gravity(q) + K * (q - th)
        motors = J * ddth - K * (q - th)
        np.testing.assert_allclose(links, 0, atol=1e-10)
        np.testing.assert_allclose(motors, u, atol=1e-10)


def test_rigid_torque_of_all_samples_is_the_per_sample_link_torque(rng):
    """The batched link torque (the feasibility check's) is M(q) ddq + c + g of each sample; and, through the
    compiled accel, the torque that gives a state its link acceleration: τ = K(θ − q) for the accel's ddq."""
    plant = TwoLinkElastic(m2=1.3)
    q, dq, ddq = (rng.uniform(-3, 3, (50, 2)) for _ in range(3))
    per_sample = np.array([plant.mass_matrix(q[j]) @ ddq[j] + plant.bias(q[j], dq[j]) for j in range(50)])
    np.testing.assert_allclose(plant.rigid_torque(q, dq, ddq), per_sample, rtol=1e-13, atol=1e-12)
    x = np.concatenate([q[0], dq[0], rng.uniform(-3, 3, 4)])
    a, b = np.empty(2), np.empty(2)
    accel(plant.kernel_params(), x, np.zeros(2), a, b)
    spring = np.asarray(plant.K) * (x[4:6] - x[:2])
    np.testing.assert_allclose(plant.rigid_torque(q[:1], dq[:1], a[None])[0], spring, rtol=1e-10, atol=1e-9)


def test_rest_state_is_an_equilibrium_of_the_links():
    plant = TwoLinkElastic()
    x = plant.rest_state(np.array([-1.57, 2.967]))
    ddq, ddth = np.empty(2), np.empty(2)
    accel(plant.kernel_params(), x, np.zeros(2), ddq, ddth)
    np.testing.assert_allclose(ddq, 0, atol=1e-12)


def test_mass_matrix_is_symmetric_positive_definite(rng):
    plant = TwoLinkElastic()
    for q in rng.uniform(-np.pi, np.pi, (20, 2)):
        M = plant.mass_matrix(q)
        assert M[0, 1] == M[1, 0]
        assert np.all(np.linalg.eigvalsh(M) > 0)


@pytest.mark.parametrize("field,value", [("m1", -0.5), ("L2", 0.0), ("K", (1000.0, -1.0)), ("g", -9.8),
                                          ("Fm", (0.0, -0.1)), ("J", (5.0, 5.0, 5.0))])
def test_non_physical_parameters_are_rejected_by_name(field, value):
    with pytest.raises(ConfigError, match=field):
        TwoLinkElastic(**{field: value})


def test_scaled_changes_only_the_named_parameter():
    p = TwoLinkElastic().scaled({"m2": 1.2})
    assert p.m2 == pytest.approx(0.6) and p.m1 == 0.5
    with pytest.raises(ConfigError, match="m3"):
        TwoLinkElastic().scaled({"m3": 2.0})


def test_scaled_m_scales_both_link_masses_and_composes_with_one():
    p = TwoLinkElastic().scaled({"m": 2.0, "m2": 1.5})
    assert (p.m1, p.m2, p.L1, p.J) == (1.0, 1.5, 1.0, (5.0, 5.0))

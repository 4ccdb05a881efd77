"""Analytic cases for the lifted and frequency-domain convergence checks."""

import numpy as np
import pytest
from scipy.linalg import toeplitz

from flexilc.analysis.convergence import one_trial_norm, predict_errors, spectral_radius
from flexilc.analysis.frequency import convergence_factor, q_gain, unstable_bands
from flexilc.analysis.lifted import LiftedModel, OneTrialMaps
from flexilc.learners import ErrorSignal, HigherOrderILC, ZeroPhaseLowPass


def lifted_first_order_plant(a: float, b: float, N: int, delay: int = 1) -> np.ndarray:
    """Lifted map of y(z) = b z^{-(delay-1)} / (1 - a z^{-1}) u(z): Toeplitz with h_k = b a^{k-delay+1}."""
    k = np.arange(N)
    h = np.where(k >= delay - 1, b * a ** np.clip(k - delay + 1, 0, None), 0.0)
    return toeplitz(h, np.zeros(N))


def law(A, B, q_filter=None):
    return HigherOrderILC(A=np.array(A, float)[:, None], B=np.array(B, float)[:, None],
                          error=ErrorSignal(1.0, 0.0, 0.0), q_filter=q_filter)


def test_scalar_p_type_spectral_radius_and_two_norm_closed_form():
    """y_{j+1} = a y_j + b u_j with a one-sample lead, P-type gain L: ρ = |1 − Lb| exactly,
    and ‖I − LH‖₂ tends to sup_ω |1 − Lb / (1 − a e^{−jω})| = 2/3 for a = 0.5, b = 1, L = 0.5."""
    a, b, L, N = 0.5, 1.0, 0.5, 400
    H = lifted_first_order_plant(a, b, N)
    maps = OneTrialMaps(law([1.0], [L]), LiftedModel(G_q=H, H=H, n=1))
    rho = spectral_radius(maps)
    assert "exact" in rho["method"]
    assert rho["value"] == pytest.approx(abs(1 - L * b), abs=1e-12)
    assert one_trial_norm(maps) == pytest.approx(2 / 3, abs=2e-3)
    # a dense eigenvalue solver on the same, strongly non-normal, matrix is not to be trusted:
    # the exact spectrum is the single point 0.5, the structured answer above
    M = np.eye(N) - L * H
    assert np.allclose(np.diag(M), 0.5)


def test_first_order_without_markov_parameter_has_rho_one():
    """Without the lead the lifted map is strictly lower triangular: ρ = 1 for any gain."""
    H = lifted_first_order_plant(0.5, 1.0, 100, delay=2)
    rho = spectral_radius(OneTrialMaps(law([1.0], [0.7]), LiftedModel(G_q=H, H=H, n=1)))
    assert rho["value"] == pytest.approx(1.0, abs=1e-12)


def test_third_order_recursion_roots_on_a_scalar_plant():
    """Scalar plant with first Markov parameter h: the companion roots of
    w³ − Σ (A_i − B_i h) w^{3−i} give ρ, and the predicted error decays at that rate."""
    A, B, h, N = [1.2, -0.15, -0.05], [0.5, -0.05, 0.02], 0.8, 200
    H = lifted_first_order_plant(0.3, h, N)
    learner = law(A, B)
    maps = OneTrialMaps(learner, LiftedModel(G_q=H, H=H, n=1))
    roots = np.roots([1.0, *[-(A[i] - B[i] * h) for i in range(3)]])
    assert spectral_radius(maps)["value"] == pytest.approx(np.abs(roots).max(), rel=1e-10)
    # pure gain plant: every sample follows the scalar recursion, so the error decays like ρ^k
    # (complex roots: measure the mean rate over 20 trials, not one ratio)
    Hd = h * np.eye(N)
    pred = predict_errors(learner, LiftedModel(G_q=Hd, H=Hd, n=1), np.ones((N, 1)), np.ones((N, 1)), 25)
    rate = (pred["norm_eps"][24] / pred["norm_eps"][4]) ** (1 / 20)
    assert rate == pytest.approx(np.abs(roots).max(), rel=0.05)


def test_zero_phase_q_counts_as_its_gain_squared():
    """A plant where |Q|·|1 − LH| > 1 somewhere but |Q|²·|1 − LH| < 1 everywhere:
    the forward–backward filter converges, and only the |Q|² rule says so."""
    a, d, L, dt = 0.5, 5, 0.8, 1.0
    Q = ZeroPhaseLowPass(cutoff_hz=0.08, order=1, dt=dt)
    learner = law([1.0], [L], q_filter=Q)
    omega = np.linspace(1e-3, np.pi, 3000)
    Hw = ((1 - a) / (1 - a * np.exp(-1j * omega)) * np.exp(-1j * omega * (d - 1)))[:, None, None]
    factor = convergence_factor(learner, Hw, q_gain(learner, omega))
    one_pass = np.sqrt(q_gain(learner, omega)) * np.abs(1 - L * Hw[:, 0, 0])
    assert factor.max() < 0.95 and one_pass.max() > 1.05
    assert unstable_bands(omega, factor) == [] and unstable_bands(omega, one_pass)
    # the lifted map with the real forward-backward filter agrees: a contraction
    N = 600
    H = lifted_first_order_plant(a, 1 - a, N, delay=d)
    assert one_trial_norm(OneTrialMaps(learner, LiftedModel(G_q=H, H=H, n=1))) < 1.0


def test_unstable_bands_are_contiguous_intervals():
    omega = np.arange(10.0)
    factor = np.array([0.5, 1.2, 1.3, 0.9, 0.9, 1.0, 0.2, 0.3, 1.1, 1.1])
    assert unstable_bands(omega, factor) == [(1.0, 2.0), (5.0, 5.0), (8.0, 9.0)]

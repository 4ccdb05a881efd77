"""The Q-filter's own Butterworth design and forward–backward filter against scipy.signal's, bit for bit."""

import numpy as np
import pytest
from scipy import signal

from flexilc.learners.q_filter import MAX_ORDER, ZeroPhaseLowPass, _initial_state, butterworth_sos


@pytest.mark.parametrize("order", range(1, MAX_ORDER + 1))
def test_the_design_and_rest_state_are_scipys_to_the_last_bit(order):
    for wn in (0.0008, 0.008, 0.05, 0.3, 0.5, 0.9, 0.99):
        sos = butterworth_sos(order, wn)
        assert np.array_equal(sos, signal.butter(order, wn, output="sos")), (order, wn)
        assert np.array_equal(_initial_state(sos), signal.sosfilt_zi(sos)), (order, wn)


@pytest.mark.parametrize("order,cutoff_hz", [(1, 4.0), (2, 0.4), (2, 4.0), (3, 40.0), (6, 0.4), (12, 4.0), (5, 400.0)])
def test_filtering_is_scipys_sosfiltfilt_to_the_last_bit_in_every_shape(order, cutoff_hz, rng):
    Q = ZeroPhaseLowPass(cutoff_hz, order, 1e-3)
    for shape in [(3001,), (3001, 2), (400, 2, 3), (2, 2)]:
        x = rng.standard_normal(shape)
        expected = signal.sosfiltfilt(Q._sos, x, axis=0, padtype="even", padlen=shape[0] - 1)
        y = Q(x)
        assert y.shape == x.shape and np.array_equal(y, expected), (shape, np.max(np.abs(y - expected)))


def test_the_gain_is_scipys_frequency_response_squared():
    Q = ZeroPhaseLowPass(4.0, 6, 1e-3)
    omega = np.linspace(0.0, 3000.0, 301)
    _, h = signal.sosfreqz(Q._sos, worN=omega * 1e-3)
    np.testing.assert_allclose(Q.gain(omega), np.abs(h) ** 2, rtol=1e-12, atol=1e-15)


def test_a_cutoff_too_low_to_design_is_a_config_error_naming_it():
    from flexilc.errors import ConfigError
    with pytest.raises(ConfigError, match=r"learner\.q_filter\.cutoff_hz = 2\.22045e-16 Hz is too low"):
        ZeroPhaseLowPass(2.220446049250313e-16, 2, 1e-3)


@pytest.mark.parametrize(("order", "cutoff_hz", "n"), [(1, 5.0, 2), (2, 3.0, 37), (3, 8.0, 400), (MAX_ORDER, 2.0, 301)])
def test_the_adjoint_is_the_transpose_of_the_filter_as_a_matrix(order, cutoff_hz, n, rng):
    """𝒬ᵀ y in O(N) against the dense matrix of the filter (its columns: the filtered unit vectors), and the
    adjoint identity <𝒬 x, y> = <x, 𝒬ᵀ y>, in two columns at once and in the (N, a, b) shape the learner uses."""
    f = ZeroPhaseLowPass(cutoff_hz=cutoff_hz, order=order, dt=1e-3)
    Q = f(np.eye(n))
    assert not np.allclose(Q, Q.T)  # the edges: the transpose is not the filter itself
    y = rng.standard_normal((n, 2))
    np.testing.assert_allclose(f.adjoint(y), Q.T @ y, rtol=0, atol=1e-12 * np.abs(Q.T @ y).max())
    x = rng.standard_normal((n, 2))
    assert np.isclose(np.vdot(f(x), y), np.vdot(x, f.adjoint(y)), rtol=1e-12)
    y3 = rng.standard_normal((n, 2, 3))
    np.testing.assert_allclose(f.adjoint(y3), (Q.T @ y3.reshape(n, -1)).reshape(y3.shape), rtol=0,
                               atol=1e-12 * np.abs(y3).max())

"""flexilc.reference.spline: the quintic spline through a sampled q_d(t), checked against the analytic septic move."""

import numpy as np
import pytest

from flexilc.reference.spline import spline
from tests.helpers.motion import septic_move

FINE = np.arange(0.0, 3.0005, 1e-3)


@pytest.mark.parametrize("dt,tol", [(1e-3, (1e-9, 1e-6, 1e-4)), (4e-3, (1e-10, 1e-7, 1e-4))], ids=["1ms", "4ms"])
def test_the_spline_of_the_sampled_septic_move_is_the_move_at_every_1ms_sample(dt, tol):
    """The issue's bounds at 1 ms (1e-9 rad, 1e-6 rad/s, 1e-4 rad/s²) and, sampled at 4 ms, read at 1 ms
    (between the samples): 1e-10 rad, 1e-7 rad/s, 1e-4 rad/s² (measured 2.1e-11, 2.0e-8, 1.4e-5: a quintic's
    errors go as dt⁶, dt⁵, dt⁴ and are largest where the move's snap steps, at 0 and t_end)."""
    t = np.round(np.arange(0.0, 3.0 + dt / 2, dt), 12)
    ref = spline(t, septic_move(t)[0])
    for got, want, bound in zip(ref.sample(FINE), septic_move(FINE), tol, strict=False):
        assert np.max(np.abs(got - want)) < bound


def test_the_spline_is_c4_across_its_knots_and_interpolates(rng):
    """Left and right limits of q … q'''' agree at every interior knot (to rounding, relative to each
    derivative's size); the spline passes through every sample."""
    t = np.sort(np.r_[0.0, rng.uniform(0.0, 1.0, 30), 1.0])
    q = np.stack([np.sin(3 * t), np.cos(5 * t) * t], axis=1)
    ref = spline(t, q)
    np.testing.assert_allclose(ref.sample(t)[0], q, atol=1e-12)
    width = np.diff(ref.breaks)
    for r in range(5):
        right = np.stack([np.polyval(np.polyder(ref.coeffs[k, :, 0], r), 0.0) for k in range(1, len(width))])
        left = np.stack([np.polyval(np.polyder(ref.coeffs[k, :, 0], r), width[k]) for k in range(len(width) - 1)])
        scale = np.max(np.abs(right))
        assert np.max(np.abs(right - left)) < 1e-7 * scale, r
    jump5 = [np.polyder(ref.coeffs[k, :, 0], 5)[0] for k in range(len(width))]
    assert np.ptp(jump5) > 1  # only the fifth derivative steps


def test_end_conditions_come_from_the_given_first_and_last_rates():
    """Given dq, ddq at the ends (here not at rest), the spline starts and ends with them."""
    t = np.linspace(0.0, 1.0, 21)
    q = np.stack([t**2, np.sin(t)], axis=1)
    dq = np.array([[0.0, 1.0], [2.0, np.cos(1.0)]])
    ddq = np.array([[2.0, 0.0], [2.0, -np.sin(1.0)]])
    _, dq_s, ddq_s = spline(t, q, (dq, ddq)).sample(np.array([0.0, 1.0 - 1e-12]))
    np.testing.assert_allclose(dq_s, dq, atol=1e-9)
    np.testing.assert_allclose(ddq_s, ddq, atol=1e-8)

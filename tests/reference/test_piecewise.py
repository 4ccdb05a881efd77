"""flexilc.reference.piecewise: the compiled evaluation of polynomials between breakpoints, held at rest outside."""

import numpy as np
import pytest

from flexilc.errors import ConfigError
from flexilc.reference.piecewise import PiecewisePolynomial, from_derivatives


def polynomials(rng, breaks, degree=5, n=3):
    return PiecewisePolynomial(np.asarray(breaks, float), rng.normal(size=(len(breaks) - 1, degree + 1, n)))


def by_numpy(ref, t):
    """q, dq, ddq of ``ref`` at ``t`` inside its breakpoints, by numpy.polyval on each interval."""
    k = np.searchsorted(ref.breaks, t, side="right") - 1
    out = np.empty((3, len(t), ref.n_joints))
    for j, (kj, tj) in enumerate(zip(k, t, strict=True)):
        for i in range(ref.n_joints):
            c = ref.coeffs[kj, :, i]
            s = tj - ref.breaks[kj]
            out[:, j, i] = [np.polyval(c, s), np.polyval(np.polyder(c), s), np.polyval(np.polyder(c, 2), s)]
    return out


@pytest.mark.parametrize("breaks", [np.linspace(0.0, 2.0, 41), [0.0, 0.01, 0.3, 0.31, 1.7, 2.0]],
                         ids=["uniform", "uneven"])
def test_horner_with_derivatives_matches_polyval_on_every_interval(rng, breaks):
    """Uniform breaks (found by the grid guess) and uneven ones (by the binary search), at random times and
    at the breakpoints themselves, where the interval on the right applies."""
    ref = polynomials(rng, breaks)
    t = np.sort(np.r_[rng.uniform(0.0, 2.0, 400), np.asarray(breaks)[:-1]])
    for got, want in zip(ref.sample(t), by_numpy(ref, t), strict=True):
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12)


def test_held_at_rest_before_the_first_and_after_the_last_breakpoint(rng):
    ref = polynomials(rng, [0.5, 1.0, 2.0])
    q, dq, ddq = ref.sample(np.array([-1.0, 0.0, 0.5, 2.0, 2.5, 100.0]))
    first = ref.coeffs[0, -1]  # the constant terms at x_0
    last = [np.polyval(ref.coeffs[-1, :, i], 1.0) for i in range(3)]
    np.testing.assert_array_equal(q[:3], np.broadcast_to(first, (3, 3)))
    np.testing.assert_allclose(q[3:], np.broadcast_to(last, (3, 3)), rtol=1e-14)
    assert not np.any(dq[[0, 1, 3, 4, 5]]) and not np.any(ddq[[0, 1, 3, 4, 5]])
    assert np.all(dq[2] != 0)  # at x_0 itself the move has begun


def test_from_derivatives_puts_taylor_coefficients_at_each_left_end(rng):
    """q(x_k + s) = Σ q^(r)(x_k) s^r / r!: the values and derivatives given come back at the left ends."""
    derivatives = rng.normal(size=(2, 6, 2))
    ref = from_derivatives(np.array([0.0, 1.0, 3.0]), derivatives)
    q, dq, ddq = ref.sample(np.array([0.0, 1.0]))
    np.testing.assert_allclose(np.stack([q, dq, ddq], axis=1), derivatives[:, :3], rtol=1e-14)


def test_kernel_params_pack_the_sizes_breaks_and_coefficients_per_joint(rng):
    ref = polynomials(rng, [0.0, 1.0, 2.0], degree=3, n=2)
    p = ref.kernel_params()
    assert p[:2].tolist() == [2, 1.0] and p[2:5].tolist() == [0.0, 1.0, 2.0] and p.size == 5 + 2 * 2 * 8
    np.testing.assert_array_equal(p[5:13], np.r_[np.zeros(4), ref.coeffs[0, :, 0]])  # interval 0, joint 1, padded to degree 7
    np.testing.assert_array_equal(p[13:21], np.r_[np.zeros(4), ref.coeffs[0, :, 1]])
    assert ref.t_end == 2.0 and ref.n_joints == 2


@pytest.mark.parametrize("breaks,shape", [([0.0, 1.0, 1.0], (2, 2, 1)), ([0.0], (0, 2, 1)), ([0.0, 1.0], (2, 2, 1)),
                                          ([0.0, 1.0], (1, 9, 1))])
def test_breaks_that_do_not_increase_or_do_not_fit_the_coefficients_are_refused(breaks, shape):
    with pytest.raises(ConfigError, match="reference: "):
        PiecewisePolynomial(np.array(breaks), np.ones(shape))

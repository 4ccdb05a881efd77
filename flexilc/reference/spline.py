"""A sampled q_d(t) as a quintic interpolating spline: the polynomials of ``reference.kind=table``.

Why quintic: from the motor torque u to the link angle q an elastic joint has relative degree 4
(u → θ̈ → θ → q through the spring: q'''' is the first derivative u reaches), so a reference the arm can
follow with a bounded, continuous torque needs a continuous jerk: q_d ∈ C³. A cubic spline (C²) steps its
jerk at every sample; the quintic B-spline through every sample (:func:`scipy.interpolate.make_interp_spline`,
k = 5) is C⁴ and its q_d, dq_d, ddq_d are the analytic derivatives of one polynomial per interval.

At the ends a quintic takes two conditions each: given the first and last rows' dq and ddq (the table's
optional columns) it takes them, so a table that ends at rest ends at rest exactly; without them, the
not-a-knot conditions of ``make_interp_spline`` (no extra knots at the samples next to each end).
"""

from __future__ import annotations

import numpy as np
from scipy.interpolate import make_interp_spline

from flexilc.reference.piecewise import PiecewisePolynomial, from_derivatives

DEGREE = 5


def spline(t: np.ndarray, q: np.ndarray, ends: tuple[np.ndarray, np.ndarray] | None = None) -> PiecewisePolynomial:
    """The quintic spline through the samples ``q`` (rad, shape (N, n)) at the increasing times ``t``
    (s, shape (N,), N ≥ 6), as one polynomial per interval between samples.

    Parameters
    ----------
    ends : (dq, ddq) or None
        First and last velocity (rad/s) and acceleration (rad/s²), each shape (2, n): the end conditions;
        None takes not-a-knot ends.
    """
    bc = None if ends is None else ([(1, ends[0][0]), (2, ends[1][0])], [(1, ends[0][-1]), (2, ends[1][-1])])
    curve = make_interp_spline(t, q, k=DEGREE, bc_type=bc, axis=0)
    # Its knots are samples (not-a-knot leaves out the two next to each end): one polynomial per sample
    # interval, so that the breaks of a constant-rate table are uniform and the kernel's grid guess exact.
    derivatives = np.stack([curve(t[:-1], nu=r) for r in range(DEGREE + 1)], axis=1)
    return from_derivatives(t, derivatives)

"""flexilc.reference.septic: the rest-to-rest septic move and the waypoint legs within their limits."""

import numpy as np
import pytest

from flexilc.errors import ConfigError
from flexilc.reference.septic import PEAKS, leg_durations, septic, waypoints
from tests.helpers.motion import Q0, Q_FINAL, T_END, septic_move

POSES = [[0.0, 0.0, 0.5], [1.0, -0.4, 0.5], [0.2, 0.6, -0.3], [0.2, 0.0, 0.0]]
V, A, J = [2.0, 1.0, 3.0], [8.0], [60.0, 20.0, 100.0]


def test_the_move_and_its_derivatives_are_the_analytic_septics():
    t = np.linspace(-0.5, 3.0, 3501)
    got = septic(list(Q0), list(Q_FINAL), T_END).sample(t)
    want = septic_move(t)
    for g, w, tol in zip(got, want, (1e-12, 1e-12, 1e-11), strict=False):
        np.testing.assert_allclose(g, w, rtol=0, atol=tol)


def test_it_is_c3_at_rest_at_both_ends():
    """q at q0 and q_final, dq, ddq and the jerk (the polynomial's own third derivative) zero at t = 0 and
    t_end: the hold before and after joins it without a step up to the jerk."""
    ref = septic(list(Q0), list(Q_FINAL), T_END)
    q, dq, ddq = ref.sample(np.array([0.0, T_END]))
    np.testing.assert_allclose(q, [Q0, Q_FINAL], rtol=0, atol=1e-13)
    assert np.max(np.abs(dq)) < 1e-14 and np.max(np.abs(ddq)) < 1e-13
    jerk = [[np.polyval(np.polyder(ref.coeffs[0, :, i], 3), s) for i in range(2)] for s in (0.0, T_END)]
    assert np.max(np.abs(jerk)) < 1e-12
    assert abs(np.polyval(np.polyder(ref.coeffs[0, :, 0], 4), 0.0)) > 1  # C³, not C⁴: the snap steps at the ends


def test_the_peaks_of_the_shape_are_the_closed_form_ones():
    """|s'| peaks at τ = 1/2 with 140/64, |s'''| at the ends' inner extremum with 52.5; |s''| checked on a fine grid."""
    tau = np.linspace(0.0, 1.0, 200001)
    _, ds, dds, ddds = septic_move(tau, 0.0, 1.0, 1.0)
    assert PEAKS[0] == pytest.approx(35 / 16, rel=1e-14) and PEAKS[2] == pytest.approx(52.5, rel=1e-13)
    np.testing.assert_allclose([ds.max(), np.abs(dds).max(), np.abs(ddds).max()], PEAKS, rtol=1e-9)


def test_waypoint_legs_respect_every_limit_on_the_samples_and_one_binds_per_leg():
    """At 1 ms: |dq| ≤ v_max, |ddq| ≤ a_max and the jerk's sample differences |Δddq / Δt| ≤ j_max on every
    joint; and each leg is as short as allowed: some joint reaches some limit in it to 0.1 %."""
    ref = waypoints(POSES, V, A, J, dwell=0.2, n=3, T=10.0)
    dt = 1e-3
    t = np.arange(0.0, ref.t_end + 0.1, dt)
    q, dq, ddq = ref.sample(t)
    jerk = np.diff(ddq, axis=0) / dt
    limits = np.broadcast_to(np.array([V, A * 3, J]), (3, 3))
    for signal, limit in zip((dq, ddq, jerk), limits, strict=True):
        assert np.all(np.abs(signal) <= limit * (1 + 1e-9))
    durations = leg_durations(np.array(POSES), *limits)
    legs = np.cumsum(np.r_[0.0, np.column_stack([durations, np.full(3, 0.2)]).ravel()[:-1]])  # leg, dwell, leg, …
    np.testing.assert_allclose(ref.breaks, legs, rtol=1e-14)
    for start, end in zip(ref.breaks[0::2], ref.breaks[1::2], strict=True):
        inside = (t >= start) & (t < end)
        reach = max(np.max(np.abs(s[inside[:len(s)]]) / lim) for s, lim in zip((dq, ddq, jerk), limits, strict=True))
        assert reach > 0.999
    np.testing.assert_allclose(q[t >= ref.t_end], np.broadcast_to(POSES[-1], q[t >= ref.t_end].shape), atol=1e-12)
    np.testing.assert_allclose(ref.sample(ref.breaks[1:2] + 0.1)[0][0], POSES[1], atol=1e-13)  # held in the dwell


@pytest.mark.parametrize("kwargs,message", [
    (dict(waypoints=[[0.0, 0.0, 0.0]]), r"reference.waypoints needs at least 2 poses \(start and goal\), got 1"),
    (dict(waypoints=None), "reference.waypoints needs at least 2 poses"),
    (dict(v_max=[2.0, -1.0, 1.0]), "reference.v_max, joint 2: -1 is not a limit > 0"),
    (dict(j_max=[0.0]), "reference.j_max, joint 1: 0 is not a limit > 0"),
    (dict(a_max=[1.0, 2.0]), r"reference.a_max must be one number or 3 numbers \(one per joint\), got \[1.0, 2.0\]"),
    (dict(waypoints=[[0.0, 0.0, 0.0], [1.0, 0.0]]),
     r"reference.waypoints\[1\] must be a pose of 3 angles \(rad\), one per joint, got \[1.0, 0.0\]"),
    (dict(waypoints=[[0.0, 0.0, 0.0], [1.0, "a", 0.0]]), r"reference.waypoints\[1\] must hold finite numbers \(rad\)"),
    (dict(waypoints=[[0.0, 0.0, 0.0], [0.0, 0.0, 0.0]]), r"reference.waypoints\[0\] and \[1\] are the same pose"),
    (dict(dwell=-0.1), "reference.dwell must be ≥ 0 s, got -0.1"),
    (dict(T=1.0), r"reference.waypoints: the motion takes \d\.\d+ s within the limits, beyond sim.T = 1 s"),
])
def test_bad_waypoints_and_limits_are_one_error_naming_the_key(kwargs, message):
    args = dict(waypoints=POSES, v_max=V, a_max=A, j_max=J, dwell=0.0, n=3, T=10.0) | kwargs
    with pytest.raises(ConfigError, match=message):
        waypoints(**args)


def test_septic_refuses_a_move_of_no_duration_or_mismatched_ends():
    with pytest.raises(ConfigError, match="reference.t_end must be > 0, got 0"):
        septic([0.0], [1.0], 0.0)
    with pytest.raises(ConfigError, match="reference: q0 and q_final need the same length, got 1 and 2"):
        septic([0.0], [1.0, 2.0], 1.0)

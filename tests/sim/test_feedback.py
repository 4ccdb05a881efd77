import numpy as np
import pytest

from flexilc.errors import ConfigError
from flexilc.sim.feedback import link_pd, motor_pd


def test_link_pd_forms_match_eq26(rng):
    k1, k2, k3 = 100.0, 10.0, 200.0
    for _ in range(10):
        x, qd, dqd, v = rng.normal(size=8), rng.normal(size=2), rng.normal(size=2), rng.normal(size=2)
        q, dq, dth = x[:2], x[2:4], x[6:]
        stab = link_pd(k1, k2, k3).torque(x, qd, dqd, v)
        printed = link_pd(k1, k2, k3, signs="printed").torque(x, qd, dqd, v)
        np.testing.assert_allclose(stab, k1 * (qd - q) - k2 * dq - k3 * (dth - dq) + v)
        np.testing.assert_allclose(printed, k1 * (q - qd) - k2 * dq + k3 * (dth - dq) + v)


def test_motor_pd_matches_eq3(rng):
    x, qd, dqd, v = rng.normal(size=8), rng.normal(size=2), rng.normal(size=2), rng.normal(size=2)
    u = motor_pd([500, 400], 100).torque(x, qd, dqd, v)
    np.testing.assert_allclose(u, np.array([500, 400]) * (qd - x[4:6]) + 100 * (dqd - x[6:]) + v)


def test_bad_gains_are_named():
    with pytest.raises(ConfigError, match="k2"):
        link_pd(100, [1, 2, 3], 200)
    with pytest.raises(ConfigError, match="signs"):
        link_pd(100, 10, 200, signs="flipped")

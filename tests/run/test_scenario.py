import numpy as np
import pytest

from flexilc.errors import ConfigError
from flexilc.run.scenario import Scenario


def test_measurement_noise_has_the_configured_std_and_sign_convention():
    sc = Scenario(noise_std=(1e-3, 2e-3, 5e-3))
    errors = np.zeros((3, 20000, 2))
    measured = sc.measure(errors, np.random.default_rng(0))
    np.testing.assert_allclose(measured.std(axis=(1, 2)), [1e-3, 2e-3, 5e-3], rtol=0.02)
    assert abs(measured.mean()) < 1e-4


def test_no_noise_returns_the_true_errors():
    e = np.ones((3, 5, 2))
    assert Scenario().measure(e, np.random.default_rng(0)) is e


@pytest.mark.parametrize("kwargs,named", [({"noise_std": (-1.0, 0.0, 0.0)}, "noise.q"),
                                          ({"plant_factors": {"m2": 0.0}}, "m2"),
                                          ({"delta": (np.nan, 0.0)}, "delta")])
def test_bad_scenarios_are_named(kwargs, named):
    with pytest.raises(ConfigError, match=named):
        Scenario(**kwargs)

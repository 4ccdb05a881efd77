"""Putting a log's samples on the grid (flexilc.io.measured.on_grid): analytic cases of jitter, gaps and rates."""

import numpy as np
import pytest

from flexilc.errors import ConfigError
from flexilc.io.measured import Stamps, check_jitter, on_grid
from flexilc.sim.grid import TimeGrid

GRID = TimeGrid(dt=0.001, T=0.5)
N = GRID.n_samples


def stamps(t):
    return Stamps(t, "log.parquet: column 't'", lambda i: f"row {i}")


def jittered(J, seed=0):
    delta = np.random.default_rng(seed).uniform(-J, J, N)
    delta[0] = 0.0
    return GRID.t + delta


def test_exact_stamps_are_taken_as_they_are():
    a = np.random.default_rng(1).standard_normal((N, 2))
    out = on_grid(stamps(GRID.t.copy()), {"q": a, "v": 2 * a}, GRID, resample=False, jitter=0.1)
    assert out["q"] is a and np.array_equal(out["v"], 2 * a)


def test_jittered_stamps_interpolate_a_line_exactly_and_hold_the_input():
    t = jittered(50e-6)
    line = np.stack([3.0 * t - 1.0, -2.0 * t], axis=1)  # a signal linear in time: linear interpolation is exact
    held = np.random.default_rng(2).standard_normal((N, 2))
    out = on_grid(stamps(t), {"q": line, "v": held}, GRID, resample=False, jitter=0.1)
    inner = slice(0, -1)  # the last grid time may lie after the last stamp (np.interp holds the value there)
    np.testing.assert_allclose(out["q"][inner], np.stack([3.0 * GRID.t - 1.0, -2.0 * GRID.t], axis=1)[inner],
                               rtol=0, atol=1e-12)
    assert np.array_equal(out["v"], held), "an input applied sample by sample: sample i at grid time i"


def test_a_parabola_is_off_by_at_most_the_stated_interpolation_bound():
    J, c = 50e-6, 7.0  # s'' = 2c everywhere
    t = jittered(J, seed=4)
    out = on_grid(stamps(t), {"q": c * t[:, None] ** 2, "v": np.zeros((N, 1))}, GRID, resample=False, jitter=0.1)
    err = np.abs(out["q"][:-1, 0] - c * GRID.t[:-1] ** 2)
    bound = 0.5 * J * (GRID.dt + J) * 2 * c
    print(f"parabola: max error {err.max():.3g}, bound {bound:.3g}")
    assert 0.1 * bound < err.max() <= bound


@pytest.mark.parametrize(("how", "words"), [
    ("gap", "row 301: a gap or uneven step (0.02 s against 0.001 s elsewhere, measured.jitter = 0.1·sim.dt)"),
    ("too_jittery", "a gap or uneven step"),
    ("other_rate", "sampling period 0.002 s, the config's sim.dt is 0.001 s (set measured.resample=true"),
    ("short", "400 samples per joint (0 … 0.399 s), the config's horizon needs 501"),
])
def test_gaps_jitter_rate_and_horizon_are_one_line_naming_the_sample(how, words):
    t = {"gap": np.r_[GRID.t[:301], GRID.t[301:] + 0.019],
         "too_jittery": GRID.t + np.where(np.arange(N) == 200, 250e-6, 0.0),  # one stamp 0.25·dt late
         "other_rate": 2 * GRID.t,
         "short": GRID.t[:400]}[how]
    with pytest.raises(ConfigError) as caught:
        on_grid(stamps(t), {"q": np.zeros((t.size, 1))}, GRID, resample=False, jitter=0.1)
    assert str(caught.value).startswith("log.parquet: column 't'") and words in str(caught.value), str(caught.value)


def test_another_rate_is_interpolated_when_asked():
    t = np.arange(0, GRID.T + 1e-12, 0.002)
    out = on_grid(stamps(t), {"q": np.sin(t)[:, None]}, GRID, resample=True, jitter=0.1)
    np.testing.assert_allclose(out["q"][:, 0], np.sin(GRID.t), rtol=0, atol=0.002 ** 2 / 8)  # |sin''| ≤ 1


@pytest.mark.parametrize("bad", [-0.1, 0.5, 2.0])
def test_jitter_must_be_a_fraction_below_one_half(bad):
    with pytest.raises(ConfigError, match=r"measured.jitter = .*\[0, 0.5\)"):
        check_jitter(bad)

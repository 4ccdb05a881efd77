"""flexilc.apps.bench: the table reference timed beside the closed-form one is the same move."""

import numpy as np

from flexilc.apps.bench import bench, table_loop
from flexilc.reference.piecewise import PiecewisePolynomial


def test_the_table_loop_follows_the_loops_reference_through_its_samples(default_setup):
    loop = default_setup.nominal
    table = table_loop(loop)
    assert isinstance(table.reference, PiecewisePolynomial) and table.reference.breaks.size == loop.grid.n_samples
    np.testing.assert_allclose(table.reference.sample(loop.grid.t)[0], loop.reference.sample(loop.grid.t)[0], atol=1e-12)
    assert table.plant is loop.plant and table.feedback is loop.feedback


def test_bench_reports_the_table_trial_time_and_its_ratio(default_setup):
    result = bench(default_setup.nominal, repeats=5)
    assert result["table_trial_ms"] > 0 and result["table_ratio"] == round(result["table_trial_ms"] / result["trial_ms"], 3)

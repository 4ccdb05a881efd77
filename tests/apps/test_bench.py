"""flexilc.apps.bench: the table reference timed beside the closed-form one is the same move."""

import json
import os

import numpy as np
import pytest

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


@pytest.fixture(scope="module")
def printed():
    """What one `flexilc bench --repeats 5 --batch-seeds 4 --tune-budget 3` prints (the whole command, run once for
    the tests below)."""
    from tests.helpers.cli import cli_result
    res = cli_result(None, "bench", "--repeats", "5", "--batch-seeds", "4", "--tune-budget", "3")
    assert res.returncode == 0, res.stderr
    return json.loads(res.stdout)


def test_bench_prints_one_json_object(printed):
    assert printed["trial_ms"] > 0 and printed["samples"] == 3001
    if printed["c_trial_ms"] is not None:
        assert printed["c_max_abs_diff"] < 1e-9 and printed["ratio_to_c"] > 0
    assert set(printed["planar_chain_trial_ms"]) == {"n=2", "n=3"}
    assert 0 < printed["startup_imports_s"] < printed["startup_run_s"]
    load = printed["machine"]["load_1min"]
    assert printed["machine"]["cpus"] == os.cpu_count() and len(load) == 2 and min(load) >= 0  # what it ran on


def test_the_run_cost_sets_the_runs_against_their_kernel_and_times_128_cached_builds(printed):
    """The ratios are the printed times' quotients; the kernel's 30 trials cost about 30 of bench's single trials
    (the same two-link kernel and grid; wide bounds, as the two are timed at different moments of a loaded
    machine, which still tell 30 trials from one or from 300); a run and a job include its kernel calls; 128
    builds with one cache take far less than 128 builds without it."""
    from flexilc.apps.bench import SEEDS
    cost = printed
    kernel, run, run_to = cost["kernel_30_trials_ms"], cost["run_30_trials_ms"], cost["run_to_30_trials_ms"]
    assert cost["trials"] == 30 and cost["run_cost_config"] == "learner=pd_q_first scenario=disturbance"
    assert cost["run_kernel_ratio"] == round(run / kernel, 3) and cost["run_to_kernel_ratio"] == round(run_to / kernel, 3)
    single = cost["trial_ms"]
    assert 0.25 * 30 * single < kernel < 4 * 30 * single, (kernel, single)
    assert run > 0.8 * kernel and run_to > 0.8 * kernel
    assert 0 < cost["build_128_seeds_s"] < 0.5 * SEEDS * cost["build_uncached_ms"] / 1e3 and cost["compose_ms"] > 0


def test_the_batch_figures_come_from_equal_histories(printed):
    """The four-seed batch of the bench gave the same histories as its runs one by one, and its time per trial is
    its wall time over the 4 x 30 trials."""
    assert printed["batch_equal"] is True and printed["batch_runs"] == 4
    assert abs(printed["batch_trial_ms"] * 120 / 1e3 - printed["batch_s"]) < 1e-3
    assert printed["batch_ratio"] > 0


def test_the_tune_figure_times_a_new_study_of_the_budget_given(printed):
    """Three runs of a study that starts from the shipped values: its best is no worse than what ships."""
    from flexilc.apps.bench import TUNE_STUDY
    assert printed["tune_study"] == TUNE_STUDY and printed["tune_budget"] == 3 and printed["tune_s"] > 0
    assert 0 < printed["tune_best_rad"] <= printed["tune_shipped_rad"]


def test_a_study_tune_cannot_run_is_named_not_timed():
    from flexilc.apps.bench import tune_cost
    cost = tune_cost(1, study="no_such_study")
    assert cost["tune_s"] is None and "no_such_study" in cost["tune_skipped"]

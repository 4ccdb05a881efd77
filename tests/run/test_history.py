import numpy as np
import pytest

from flexilc.run.history import SATURATION_TOL, History


def test_metrics_per_trial_and_joint():
    K, N, n = 2, 4, 2
    errors = np.zeros((K, 3, N, n))
    errors[0, 0, :, 0] = [0, -3, 1, 0]     # trial 1, e_q, joint 1
    errors[1, 0, :, 1] = [2, 2, 2, 2]      # trial 2, e_q, joint 2
    h = History(t=np.arange(N) * 0.1, x=np.zeros((K, N, 4 * n)), ddq=np.zeros((K, N, n)), u=np.zeros((K, N, n)),
                v=np.zeros((K, N, n)), errors=errors, reference=np.zeros((3, N, n)))
    np.testing.assert_array_equal(h.max_abs("e_q"), [[3, 0], [0, 2]])
    np.testing.assert_allclose(h.rms("e_q"), [[np.sqrt(10 / 4), 0], [0, 2]])
    assert h.n_trials == 2 and h.n_joints == 2


def test_an_empty_history_carries_its_grid_reference_and_outcome():
    from flexilc.run.outcome import Outcome
    outcome = Outcome()
    outcome.diverge(1, 0.25, "non-finite state")
    h = History.empty(np.arange(3) * 0.1, np.ones((3, 3, 2)), {"learner": "a", "scenario": "b", "seed": 1}, outcome)
    assert h.n_trials == 0 and h.n_joints == 2 and h.x.shape == (0, 3, 8) and h.max_abs("e_q").shape == (0, 2)
    assert (h.status, h.diverged_trial, h.diverged_t, h.diverged_reason) == ("diverged", 1, 0.25, "non-finite state")
    assert h.outcome is outcome and History.empty(h.t, h.reference).status == "complete"


def test_the_saturated_fraction_counts_torques_beyond_the_limit_by_more_than_a_micro_newton_metre():
    """u_max = (2, inf): on joint 1, 2 + 5e-7 N·m (an update on the limit, within its solver's tolerance) is not
    saturated, 2 + 2e-6 and -3 are; joint 2 has no limit. The peak is the commanded |u|."""
    u = np.array([[[1.0, 1e9], [2.0 + 5e-7, 0.0], [2.0 + 2e-6, 0.0], [-3.0, 0.0]]])
    h = History.empty(np.arange(4.0), np.zeros((3, 4, 2)), u_max=np.array([2.0, np.inf]))
    h = History(t=h.t, x=np.zeros((1, 4, 8)), ddq=np.zeros((1, 4, 2)), u=u, v=np.zeros((1, 4, 2)),
                errors=np.zeros((1, 3, 4, 2)), reference=h.reference, u_max=h.u_max)
    np.testing.assert_array_equal(h.sat_frac, [[0.5, 0.0]])
    np.testing.assert_array_equal(h.max_abs_u, [[3.0, 1e9]])
    assert next(h.trials()).u_max is h.u_max and History.empty(h.t, h.reference).limits.tolist() == [np.inf] * 2


@pytest.mark.parametrize("n", range(1, 8))
def test_the_compiled_maxima_rms_and_saturation_are_numpys_formulas_to_the_last_bit(n, rng):
    """One compiled pass over the samples gives what np.abs(e).max(axis=2), np.sqrt(np.mean(e ** 2, axis=2)),
    np.abs(u).max(axis=1) and np.mean(|u| > u_max + tol, axis=1) give, for every joint count (one joint: NumPy's
    pairwise sum), trial count and length; a NaN sample makes its maximum NaN, as in NumPy."""
    for K, N in [(0, 5), (1, 2), (1, 3001), (3, 257)]:
        errors = rng.standard_normal((K, 3, N, n)) * 10.0 ** rng.uniform(-6, 2, size=(K, 3, 1, n))
        u = 5.0 * rng.standard_normal((K, N, n))
        u_max = np.where(np.arange(n) % 2 == 0, 2.0, np.inf)
        if K:
            errors[-1, 1, N // 2, 0] = np.nan
        h = History(t=np.arange(N) * 1e-3, x=np.zeros((K, N, 4 * n)), ddq=np.zeros((K, N, n)), u=u,
                    v=np.zeros((K, N, n)), errors=errors, reference=np.zeros((3, N, n)), u_max=u_max)
        np.testing.assert_array_equal(h.max_abs_all, np.abs(errors).max(axis=2), strict=True)
        np.testing.assert_array_equal(h.rms_all, np.sqrt(np.mean(errors ** 2, axis=2)), strict=True)
        np.testing.assert_array_equal(h.max_abs_u, np.abs(u).max(axis=1), strict=True)
        np.testing.assert_array_equal(h.sat_frac, np.mean(np.abs(u) > u_max + SATURATION_TOL, axis=1), strict=True)
        assert not K or (np.isnan(h.max_abs_all[-1, 1, 0]) and np.isnan(h.rms_all[-1, 1, 0]))


def test_a_blank_history_has_room_for_its_trials_and_the_empty_one_for_none():
    h = History.blank(np.arange(5) * 0.1, np.zeros((3, 5, 2)), 4)
    assert (h.x.shape, h.ddq.shape, h.u.shape, h.v.shape, h.errors.shape) == (
        (4, 5, 8), (4, 5, 2), (4, 5, 2), (4, 5, 2), (4, 3, 5, 2))
    assert all(h.x[k].flags.c_contiguous for k in range(4)) and History.empty(h.t, h.reference).n_trials == 0


def test_reading_histories_does_not_load_numba_until_a_trials_figures_are_computed():
    """flexilc collect and view import History to read saved runs; the compiled pass loads numba on first use."""
    import subprocess
    import sys
    code = ("import sys, numpy as np; from flexilc.run.history import History; before = 'numba' in sys.modules; "
            "h = History.empty(np.arange(3.0), np.zeros((3, 3, 2))); h.max_abs_all; print(before, 'numba' in sys.modules)")
    assert subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.split() == [
        "False", "True"]

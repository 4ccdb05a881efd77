"""Saved runs read back: a run that is not complete is skipped with its status and its run.json's words."""

import pytest

from flexilc.errors import DivergenceError
from flexilc.experiment.record import write_run_info
from flexilc.experiment.saved import check_run, find_runs


@pytest.mark.parametrize("info,why", [
    ({"status": "running", "pid": 1}, "status running: still running, or killed before its outputs were complete"),
    ({"status": "failed", "error": "ConfigError: trials must be ≥ 1"}, "status failed: ConfigError: trials must be ≥ 1"),
    ({"status": "interrupted", "signal": "SIGINT", "trials_completed": 3},
     "status interrupted: stopped by SIGINT after 3 trials"),
    ({"status": "diverged", "diverged_trial": 1, "diverged_t": 0.5, "diverged_reason": "non-finite state",
      "trials_completed": 0}, "status diverged with no finished trial (non-finite state)"),
    ({"status": "done"}, "status done: not a status flexilc writes"),
])
def test_a_run_that_is_not_complete_is_skipped_saying_why(tmp_path, info, why):
    write_run_info(tmp_path, info)
    assert check_run(tmp_path) == (None, why)


def test_runs_that_all_diverged_in_their_first_trial_are_the_divergence(tmp_path):
    (tmp_path / "a").mkdir()
    write_run_info(tmp_path / "a", {"status": "diverged", "diverged_trial": 1, "diverged_t": 0.5,
                                    "diverged_reason": "non-finite state", "trials_completed": 0})
    with pytest.raises(DivergenceError, match=r"trial 1 diverged at t = 0\.5000 s: non-finite state; no finished trial"):
        find_runs(tmp_path)

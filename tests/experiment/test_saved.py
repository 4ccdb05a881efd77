"""Saved runs read back: a run that is not complete is skipped with its status and its run.json's words."""

import pyarrow.parquet as pq
import pytest

from flexilc.errors import ConfigError, DivergenceError
from flexilc.experiment.experiment import Experiment
from flexilc.experiment.record import write_run_info
from flexilc.experiment.saved import E_Q_COLUMNS, SavedRun, check_run, find_runs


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


def test_e_q_is_the_errors_tables_e_q_read_alone_or_taken_from_the_whole(tmp_path):
    """SavedRun.e_q reads errors.parquet's trial, joint, t and e_q alone, and equals those columns of the whole
    table, whichever of the two is read first; a run saved without errors.parquet says so for both."""
    exp = Experiment.from_overrides("learner=pd_q_first", "trials=2", "sim.T=0.5")
    history = exp.run()
    exp.save(history, tmp_path / "all", rerun=False)
    exp.save(history, tmp_path / "none", rerun=False, histories="summary")
    assert len(pq.read_schema(tmp_path / "all" / "errors.parquet").names) > len(E_Q_COLUMNS)
    alone = find_runs(tmp_path / "all")[0]
    first = alone.e_q
    assert list(first.columns) == list(E_Q_COLUMNS) and "errors" not in alone.__dict__
    whole = SavedRun(alone.path, alone.info)
    whole.errors  # noqa: B018 - read the whole table first
    assert first.equals(whole.e_q) and first.equals(alone.errors[list(E_Q_COLUMNS)])
    assert len(first) == 2 * history.t.size * history.n_joints  # two trials, every sample and joint
    empty = find_runs(tmp_path / "none")[0]
    for read in ("e_q", "errors"):
        with pytest.raises(ConfigError, match="histories=summary"):
            getattr(empty, read)

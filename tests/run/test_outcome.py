"""One vocabulary for how a run ended: the driver's Outcome, run.json's statuses and their words."""

import pytest

from flexilc.errors import DivergenceError
from flexilc.run.outcome import Outcome, status_reason


@pytest.mark.parametrize("info,reason", [
    ({"status": "complete", "trials_completed": 3}, ""),
    ({"status": "diverged", "diverged_trial": 4, "diverged_t": 1.23456, "diverged_reason": "non-finite state"},
     "trial 4 diverged at t = 1.2346 s: non-finite state"),
    ({"status": "failed", "error": "OutputError: cannot write x: File too large"}, "OutputError: cannot write x: File too large"),
    ({"status": "failed"}, "see run.json"),
    ({"status": "interrupted", "signal": "SIGTERM", "trials_completed": 7}, "stopped by SIGTERM after 7 trials"),
    ({"status": "interrupted"}, "stopped by a signal after 0 trials"),
    ({"status": "running", "pid": 1}, "still running, or killed before its outputs were complete"),
    ({"status": "done"}, "not a status flexilc writes"),
])
def test_each_status_has_its_words(info, reason):
    assert status_reason(info) == reason


def test_an_outcome_is_what_run_json_and_the_exit_say():
    outcome = Outcome()
    assert outcome.fields() == {"status": "complete", "diverged_trial": None, "diverged_t": None, "diverged_reason": None,
                              "learner_notes": []}
    outcome.diverge(2, 0.0, "the learner could not compute the input of trial 2: singular")
    assert status_reason(outcome.fields()) == str(DivergenceError(2, 0.0, outcome.diverged_reason))

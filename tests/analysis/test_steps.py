"""Steps counts an analysis's steps and names the next trial of a loop."""

from flexilc.analysis.steps import Steps


def test_trial_loop_reports_each_trial_as_it_starts():
    calls = []
    steps = Steps(4, lambda done, total, label: calls.append((done, total, label)))
    steps("setup")
    on_trial = steps.trials("simulating", 3)
    for k in (1, 2, 3):
        on_trial(k)
    assert calls == [(0, 4, "setup"), (1, 4, "simulating trial 1/3"), (2, 4, "simulating trial 2/3"),
                     (3, 4, "simulating trial 3/3")]
    assert steps.done == 4
    Steps(1)("no one listens")   # on_step None: nothing to call

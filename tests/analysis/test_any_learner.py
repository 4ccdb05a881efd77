"""The linearised-model check of a learner that is not eq. 7: its bound says over how many trials
it is the worst ratio, and every step is reported."""

import numpy as np

from flexilc import Experiment
from tests.helpers.groups import PAPER_ARM_JACOBIANS


@PAPER_ARM_JACOBIANS
def test_norm_optimal_bound_is_the_worst_ratio_over_the_trials_it_names():
    exp = Experiment.from_overrides("learner=norm_optimal", "sim.T=0.4")
    calls = []
    long = exp.analyze(trials=6, on_step=lambda done, total, label: calls.append((done, total, label)))
    assert [c[0] for c in calls] == list(range(12)) and {c[1] for c in calls} == {12}
    assert calls[0][2] == "predicting trial 1/6" and calls[6][2] == "simulating trial 1/6"
    short = exp.analyze(trials=3)
    norms = long.predicted_norm
    np.testing.assert_allclose(short.predicted_norm, norms[:3], rtol=1e-12)
    assert long.monotonic_bound["trials"] == 6 and short.monotonic_bound["trials"] == 3
    assert long.monotonic_bound["value"] == max(norms[1:] / norms[:-1])
    assert short.monotonic_bound["value"] <= long.monotonic_bound["value"]   # more trials can only raise it
    assert "trials 1–6" in long.bound_text and "trials 1–3" in short.bound_text

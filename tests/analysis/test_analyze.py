"""The eq. 7 analysis reports each of its steps, in order, as many as it announces."""

import pytest

from flexilc import Experiment
from tests.helpers.groups import PAPER_ARM_JACOBIANS

TRIALS = 4


@PAPER_ARM_JACOBIANS
@pytest.mark.parametrize("learner", ["pd_q_first", "pd_q_third"])
def test_every_step_is_reported_once_in_order(learner):
    calls = []
    result = Experiment.from_overrides(f"learner={learner}", "sim.T=0.4").analyze(
        trials=TRIALS, on_step=lambda done, total, label: calls.append((done, total, label)))
    total = calls[0][1]
    assert [c[0] for c in calls] == list(range(total)) and {c[1] for c in calls} == {total}
    labels = [c[2] for c in calls]
    assert labels[:2] == ["linearising the first trial", "spectral radius"]
    assert labels[2:2 + 2 * TRIALS] == ([f"simulating trial {k}/{TRIALS}" for k in range(1, TRIALS + 1)]
                                        + [f"predicting trial {k}/{TRIALS}" for k in range(1, TRIALS + 1)])
    assert ("‖M_1‖₂" in labels) == (result.order == 1)
    assert labels[-3:] == [f"frequency map at the {pose} pose" for pose in ("start", "middle", "end")]
    bound = result.monotonic_bound
    if result.order == 1:   # a property of the one-trial map, not of the number of trials
        assert "trials" not in bound and result.bound_text.startswith("‖M_1‖₂ = ")
    else:                   # the worst of the K - 1 predicted one-trial ratios
        norms = result.predicted_norm
        assert bound["trials"] == TRIALS and bound["value"] == max(norms[1:] / norms[:-1])
        assert f"trials 1–{TRIALS}" in result.bound_text

"""Issue 7's bound on the shipped pd_q presets: max|e_q| ≤ 5e-3 rad at trial 10 on both joints, in
every scenario of section 6, composed as ``flexilc run experiment=sec6_<i>_<scenario>_<learner>``
composes them (so a change to a filter, a learner or a preset cannot move one past it silently)."""

import numpy as np
import pytest

from flexilc import Experiment

BOUND_RAD, TRIAL = 5e-3, 10
SCENARIOS = {"nominal": 1, "initial_error": 2, "disturbance": 3}


@pytest.mark.parametrize("scenario", SCENARIOS)
@pytest.mark.parametrize("learner", ["pd_q_first", "pd_q_third"])
def test_pd_q_preset_within_issue_7_bound_by_trial_10(learner, scenario):
    exp = Experiment.from_overrides(f"experiment=sec6_{SCENARIOS[scenario]}_{scenario}_{learner}", f"trials={TRIAL}")
    assert (exp.keys["learner"], exp.keys["scenario"]) == (learner, scenario)
    history = exp.run()
    assert history.status == "complete" and history.n_trials == TRIAL
    at_trial = history.max_abs("e_q")[TRIAL - 1]
    assert at_trial.shape == (2,)
    assert np.all(at_trial <= BOUND_RAD), f"{learner}/{scenario}: max|e_q| at trial {TRIAL} = {at_trial} rad"

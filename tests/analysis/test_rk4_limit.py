"""The RK4 step limit: the textbook limits on the axes, and on the paper's arm the step where the
simulated trial really starts to blow up."""

import numpy as np
import pytest

from flexilc.analysis.rk4_limit import loop_step_limit, rk4_gain, step_limit
from flexilc.experiment.experiment import Experiment
from flexilc.run.driver import run_trials
from flexilc.sim import ClosedLoop, TimeGrid


def test_the_limits_on_the_real_and_imaginary_axes():
    assert step_limit(np.array([-1.0])) == pytest.approx(2.785293563, rel=1e-8)  # RK4 on the negative real axis
    assert step_limit(np.array([-1e-9 + 10j, -1e-9 - 10j])) == pytest.approx(2 * np.sqrt(2) / 10, rel=1e-6)
    assert step_limit(np.array([3.0, 1j])) == np.inf  # no decaying mode: nothing to keep stable
    lam = np.array([-2.0, -1.0 + 30j, -1.0 - 30j, -50.0])
    h = step_limit(lam)
    assert rk4_gain(h * lam).max() <= 1 + 1e-9 < rk4_gain(1.001 * h * lam).max()


@pytest.fixture(scope="module")
def paper_arm():
    return Experiment.from_overrides("trials=1")


def _first_trial(exp, dt):
    """Trial 1 (v = 0) of the paper's arm simulated at step ``dt``, past any build-time check."""
    nominal = exp.nominal
    loop = ClosedLoop(nominal.plant, nominal.feedback, nominal.reference, TimeGrid(dt=dt, T=3.0), q_bound=nominal.q_bound)
    return run_trials(loop, exp.learner, exp.scenario, 1, 0)


def test_the_limit_separates_steps_that_run_from_steps_that_blow_up(paper_arm):
    limit, fastest = loop_step_limit(paper_arm.loop)
    assert limit == pytest.approx(0.0326, abs=5e-5) and fastest == pytest.approx(89.95, abs=0.01)
    assert _first_trial(paper_arm, 0.03).status == "complete"        # below the limit
    assert _first_trial(paper_arm, 0.0375).status == "diverged"      # above it: the stable loop "diverges"
    # the start pose alone would have said 0.0475 s: the modes change along the move
    assert loop_step_limit(paper_arm.loop, poses=1)[0] == pytest.approx(0.0475, abs=5e-5)

import dataclasses

import numpy as np

from flexilc.learners import NormOptimalILC
from flexilc.run.driver import run_trials
from tests.helpers.experiments import setup_for
from tests.helpers.groups import PAPER_ARM_JACOBIANS


def test_first_trial_runs_with_zero_input_and_learning_follows_eq7():
    s = setup_for("learner=first_order", "trials=2")
    h = run_trials(s.loop, s.learner, s.scenario, 2, 0)
    assert h.n_trials == 2 and h.status == "complete"
    np.testing.assert_array_equal(h.v[0], 0)
    np.testing.assert_allclose(h.v[1], 0.5 * h.errors[0, 2])   # v_2 = v_1 + B e_ddq,1 with v_1 = 0


def test_errors_are_desired_minus_true():
    s = setup_for("trials=1")
    h = run_trials(s.loop, s.learner, s.scenario, 1, 0)
    qd, dqd, ddqd = h.reference
    np.testing.assert_allclose(h.errors[0, 0], qd - h.x[0, :, :2])
    np.testing.assert_allclose(h.errors[0, 1], dqd - h.x[0, :, 2:4])
    np.testing.assert_allclose(h.errors[0, 2], ddqd - h.ddq[0])
    assert np.all(h.errors[0, 0, 0] == 0)  # nominal: q(0) = qd(0)


def test_same_seed_same_run_other_seed_other_noise():
    a = run_trials(*_disturbance(), 4, 7)
    b = run_trials(*_disturbance(), 4, 7)
    c = run_trials(*_disturbance(), 4, 8)
    np.testing.assert_array_equal(a.errors, b.errors)
    np.testing.assert_array_equal(a.v, b.v)
    assert not np.array_equal(a.v[1], c.v[1])
    np.testing.assert_array_equal(a.errors[0], c.errors[0])  # trial 1 has no learned input yet


def _disturbance():
    s = setup_for("scenario=disturbance")
    return s.loop, s.learner, s.scenario


def test_disturbance_scenario_changes_the_true_plant_only():
    s = setup_for("scenario=disturbance")
    assert s.loop.plant.m2 == 0.6 * 1.0 or abs(s.loop.plant.m2 - 0.6) < 1e-12
    assert s.nominal.plant.m2 == 0.5
    np.testing.assert_allclose(s.loop.initial_state()[:2] - s.loop.reference.sample(np.zeros(1))[0][0], 0)
    np.testing.assert_allclose(s.scenario.delta, (0.002, 0.002))


def test_divergence_keeps_finished_trials_and_reports_the_time():
    s = setup_for("feedback=paper_literal")
    h = run_trials(s.loop, s.learner, s.scenario, 5, 0)
    assert h.status == "diverged" and h.diverged_trial == 1 and h.n_trials == 0
    assert 0.0 < h.diverged_t < 3.0 and "bound" in h.diverged_reason


def test_a_learner_whose_model_diverges_ends_the_run_as_diverged():
    """A model-based learner whose nominal model leaves the admissible set under its input."""
    s = setup_for("learner=norm_optimal")
    strict_model = dataclasses.replace(s.nominal, q_bound=0.5)  # |q2| ≈ 2.97 rad at the start: the model's run fails
    loose = s.loop                                              # the true arm with the default bound
    learner = NormOptimalILC(model=strict_model, w_e=[1.0, 1.0])
    h = run_trials(loose, learner, s.scenario, 3, 0)
    assert h.status == "diverged" and h.n_trials == 1 and h.diverged_trial == 2
    assert "learner could not compute the input of trial 2" in h.diverged_reason


def _limited(*overrides):
    """The paper's arm with 8 N·m drives (the feedback alone needs 12.7 / 11.1 N·m), one second long."""
    s = setup_for("plant.u_max=[8,8]", "sim.T=1.0", *overrides)
    return s, run_trials(s.loop, s.learner, s.scenario, 3, 0)


def test_the_clip_keeps_the_predicted_torque_within_the_limits_without_wind_up():
    s, h = _limited("learner=first_order")
    u_max = s.loop.u_max
    assert np.abs(h.u[0]).max() > 12  # trial 1, v = 0: the feedback alone is beyond the limit
    for k in (1, 2):  # v_{k+1} = clip(v_k + B e_ddq,k) against trial k's feedback torque u_k − v_k
        law = h.v[k - 1] + 0.5 * h.errors[k - 1, 2]  # eq. 7 on the stored (clipped) v_k: no wind-up
        feedback = h.u[k - 1] - h.v[k - 1]
        np.testing.assert_array_equal(h.v[k], np.clip(law, -u_max - feedback, u_max - feedback))
        assert np.any(h.v[k] != law)  # the clip did act
        assert np.all(np.abs(feedback + h.v[k]) <= u_max + 1e-9)


def test_constraints_off_leaves_v_to_the_law_and_the_drive():
    s, h = _limited("learner=first_order", "learner.constraints=off")
    np.testing.assert_array_equal(h.v[1], 0.5 * h.errors[0, 2])
    np.testing.assert_array_equal(h.v[2], h.v[1] + 0.5 * h.errors[1, 2])


@PAPER_ARM_JACOBIANS
def test_an_unsolved_constrained_update_falls_back_to_the_clip_and_says_so(tmp_path, monkeypatch, capsys):
    import json

    from flexilc.cli.run_job import execute
    from flexilc.config.compose import compose_config
    from flexilc.learners.constrained import TorqueQP

    solve = TorqueQP.solve

    def one_iteration(self, model, e, u):  # forces the case: the active set cannot settle in one iteration
        self.max_iter = 1
        return solve(self, model, e, u)
    monkeypatch.setattr(TorqueQP, "solve", one_iteration)
    s, h = _limited("learner=norm_optimal")
    off = NormOptimalILC(model=s.nominal, w_e=[1.0], w_dv=[1e-8], constraints="off")
    unconstrained = off.next_input([h.v[0]], [h.errors[0]])
    feedback = h.u[0] - h.v[0]  # nominal: the model's commanded torque is the plant's
    np.testing.assert_allclose(h.v[1], np.clip(unconstrained, -8 - feedback, 8 - feedback), atol=1e-9)
    cfg = compose_config(["learner=norm_optimal", "plant.u_max=[8,8]", "sim.T=1.0", "trials=2", "output.rerun=false"])
    execute(cfg, tmp_path / "run")
    notes = json.loads((tmp_path / "run" / "run.json").read_text())["learner_notes"]
    assert notes == ["trial 2: the constrained update's QP was not solved (the active set did not settle in 1 iterations); "
                     "the input is the clipped unconstrained update"]
    warned = [line for line in capsys.readouterr().err.splitlines() if "learner:" in line]
    assert warned == [f"flexilc: warning: learner: {notes[0]}"]


def test_a_whole_run_is_its_streamed_trials_in_one_block_and_a_diverged_one_keeps_only_its_own_trials():
    """run_trials writes each trial into its slot of one block; the streamed trials (no block) are the same
    numbers. A run that ends early keeps its finished trials in arrays of their own, not views of the block."""
    from flexilc.run.driver import iterate_trials
    loop, learner, scenario = _disturbance()
    whole = run_trials(loop, learner, scenario, 3, 5)
    streamed = list(iterate_trials(loop, learner, scenario, 3, 5))
    for name in ("x", "ddq", "u", "v", "errors"):
        np.testing.assert_array_equal(getattr(whole, name), np.concatenate([getattr(h, name) for h in streamed]))
    assert [h.first_trial for h in streamed] == [1, 2, 3]
    asked = iter([False, False, True])  # asked before trials 1, 2 and 3
    stopped = run_trials(loop, learner, scenario, 4, 5, should_stop=lambda: next(asked))
    assert stopped.status == "interrupted" and stopped.n_trials == 2
    assert stopped.x.base is None and stopped.errors.base is None
    np.testing.assert_array_equal(stopped.errors, whole.errors[:2])


def test_the_compiled_trial_errors_are_the_measured_errors_of_the_states():
    from flexilc.run.driver import measured_errors, trial_errors
    s = setup_for("scenario=disturbance", "trials=1")
    h = run_trials(s.loop, s.learner, s.scenario, 1, 0)
    x, ddq = h.x[0], h.ddq[0]
    expected = measured_errors(h.reference, x[:, :2], x[:, 2:4], ddq)
    np.testing.assert_array_equal(trial_errors(s.loop, x, ddq, tuple(h.reference)), expected)
    np.testing.assert_array_equal(h.errors[0], expected)

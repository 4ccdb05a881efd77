"""flexilc.analysis.feedback_check: the feedback alone, checked on the nominal arm before trial 1."""

import json

import pytest

from flexilc import Experiment
from tests.helpers.cli import cli

#: The three-link planar arm of issue 18, item 6 (lc = L/2, I = m L²/12), on a move that ends at rest.
ARM = ["plant=planar_chain", "plant.n=3", "plant.L=[0.6,0.5,0.3]", "plant.m=[1.0,0.8,0.4]", "plant.lc=[0.3,0.25,0.15]",
       "plant.I=[0.03,0.016666666666666666,0.003]", "plant.J=[0.1]", "plant.K=[500]",
       "reference.q0=[-1.57,2.2,-0.6]", "reference.q_final=[0.26,0.87,0.5]", "reference.amplitude=null",
       "reference.omega=1.2566", "trials=1"]
LINE = ("the feedback does not hold this arm on the reference before any learning: feedback.law=link_pd (k1=[100.0], "
        "k2=[10.0], k3=[200.0], signs=stabilising): linearised along q_d its closed loop is unstable (a pole at "
        "+2.12+14.8j 1/s at t = 1.5 s, growing 2x in 0.33 s); its predicted trial 1 (nominal model, v = 0) is off by "
        "max|e_q| = [2.86, 2.17, 1.29] rad, more than the move itself (1.83 rad: worse than an arm that stays at its "
        "start); try feedback=designed (motor-side PD placed on the nominal model, feedback.bandwidth_hz, "
        "feedback.damping)")


@pytest.fixture(scope="module")
def paper_gains():
    return Experiment.from_overrides(*ARM)


def test_the_three_link_arm_is_flagged_with_the_paper_gains_and_recorded(paper_gains, tmp_path):
    exp = paper_gains
    assert exp.warnings == (LINE,)
    check = exp.feedback_check
    assert not check["ok"] and not check["stable"] and not check["trial1"]["small"]
    # the prediction is the nominal trial 1: here the plant is the model, so the run's trial 1 is it
    exp.run_to(tmp_path, rerun=False)
    record = json.loads((tmp_path / "run.json").read_text())
    assert record["warnings"] == [LINE] and record["feedback_check"]["warning"] == LINE
    assert record["max_abs_e_q_last"] == pytest.approx(check["trial1"]["max_abs_e_q"], rel=1e-12)


def test_designed_gains_pass_silently_on_the_three_link_arm():
    exp = Experiment.from_overrides(*ARM, "feedback=designed")
    check = exp.feedback_check
    assert exp.warnings == () and check["ok"] and check["warning"] is None
    assert max(check["trial1"]["max_abs_e_q"]) < 0.05 * check["trial1"]["move_size"]
    assert all(p["max_real_pole"] < 0 for p in check["poses"])


def test_the_printed_eq_26_is_unstable_at_the_poles_its_yaml_documents():
    """conf/feedback/paper_literal.yaml: at the start pose of the paper's arm the fastest-growing poles are
    +20.91 ± 56.66j 1/s (an independent linearisation, flexilc.analysis.linearize). Its trial 1 leaves the
    admissible set, which run and analyze report themselves (exit 3): the line is recorded, not added."""
    exp = Experiment.from_overrides("feedback=paper_literal", "trials=1")
    check = exp.feedback_check
    assert exp.warnings == ()
    start = check["poses"][0]
    assert start["t"] == 0 and start["max_real_pole"] == pytest.approx(20.91, abs=0.01)
    assert abs(start["imag"]) == pytest.approx(56.66, abs=0.01) and not check["stable"]
    assert check["trial1"]["diverged_t"] is not None and check["trial1"]["max_abs_e_q"] is None
    assert "leaves the admissible set" in check["warning"]


@pytest.mark.e2e  # flexilc learn-step through its entry point
def test_learn_step_says_it_before_trial_1(capsys, tmp_path):
    code, err = cli(capsys, "learn-step", "--state", tmp_path / "s", "--out", tmp_path / "v1.csv", *ARM)
    assert code == 0 and err.strip().splitlines() == [f"flexilc: warning: {LINE}"], err
    assert (tmp_path / "v1.csv").exists()


def test_a_stable_feedback_that_lets_the_arm_sag_beyond_the_move_is_flagged():
    """The paper's arm held horizontal by eq. 3's PD without gravity compensation, asked for a 0.007 rad move:
    the loop is stable, but the arm sags under g(q) (about 13.7 N·m on joint 1) by more than the move."""
    exp = Experiment.from_overrides("feedback=pd_motor", "reference.q0=[0,0]", "reference.q_final=[0.02,0.02]",
                                    "reference.amplitude=null", "learner=first_order", "sim.T=1", "trials=1")
    check = exp.feedback_check
    assert check["stable"] and not check["trial1"]["small"]
    assert max(check["trial1"]["max_abs_e_q"]) > check["trial1"]["move_size"] > 0
    assert exp.warnings == (check["warning"],) and "unstable" not in check["warning"]
    assert "feedback.law=motor_pd (kp=[500.0], kd=[100.0]): its predicted trial 1" in check["warning"]

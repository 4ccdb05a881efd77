from pathlib import Path

import pytest

from flexilc.cli.hydra_entry import one_line
from flexilc.config.compose import CONFIG_DIR, compose_config
from flexilc.experiment.experiment import Experiment
from tests.helpers.experiments import setup_for
from tests.helpers.motion import septic_table

GROUPS = ("plant", "feedback", "learner", "scenario", "reference")


@pytest.mark.parametrize("group", GROUPS)
def test_every_group_option_builds(group, tmp_path):
    from flexilc.config.build import build_plant
    for path in sorted((Path(CONFIG_DIR) / group).glob("*.yaml")):
        if group == "plant":  # arms of other sizes need their own reference (their experiment presets give one)
            plant = build_plant(compose_config([f"plant={path.stem}"]).plant)
            assert plant.n_joints >= 1 and plant.rest_state([0.0] * plant.n_joints).shape == (4 * plant.n_joints,)
        elif (group, path.stem) == ("reference", "table"):  # its file is the user's: a table of the septic move
            setup_for("reference=table", f"reference.path={septic_table(tmp_path / 'move.parquet', 1e-3)}")
        else:
            setup_for(f"{group}={path.stem}")


def test_every_experiment_preset_builds():
    presets = sorted((Path(CONFIG_DIR) / "experiment").glob("*.yaml"))
    assert presets, "experiments/ is reachable as the experiment group"
    for path in presets:
        cfg = compose_config([f"experiment={path.stem}"])
        Experiment.from_config(cfg)  # what setup_for(f"experiment={path.stem}") builds, without composing again
        assert cfg.learner.name and cfg.scenario.name


def test_paper_laws_are_exactly_model_md():
    third = setup_for("learner=third_order").learner
    first = setup_for("learner=first_order").learner
    assert third.A[:, 0].tolist() == [1.2, -0.15, -0.05]
    assert third.B[:, 1].tolist() == pytest.approx([0.5 * 1.065, -0.5 * 0.1, 0.5 * 0.035])
    assert first.A.tolist() == [[1.0, 1.0]] and first.B.tolist() == [[0.5, 0.5]]
    for law in (first, third):
        assert law.error.weights.tolist() == [0.0, 0.0, 1.0] and law.q_filter is None and law.lead == 0


@pytest.mark.parametrize("override,named", [("trails=3", "trails"), ("trials=abc", "Integer"),
                                            ("+feedback.k4=1", "k4"), ("learner.A=oops", "A"),
                                            ("scenario.noise.q=abc", "noise.q")])
def test_schema_rejects_typos_and_wrong_types(override, named):
    with pytest.raises(Exception) as info:
        setup_for(override)
    assert named in one_line(info.value)


def test_eq9_is_checked_when_a_learner_is_built():
    """The eq. 9 check travels as data on the experiment, not as a raised warning."""
    (note,) = setup_for("learner=first_order", "learner.A=[0.9]").warnings
    assert "eq. 9 does not hold" in note and "-0.0999" in note
    assert setup_for("learner=first_order").warnings == ()


def test_gains_may_be_per_joint():
    law = setup_for("learner=first_order", "learner.B=[[0.5,0.25]]").learner
    assert law.B.tolist() == [[0.5, 0.25]] and law.A.tolist() == [[1.0, 1.0]]
    with pytest.raises(Exception, match="learner.B"):
        setup_for("learner=first_order", "learner.B=[[0.5,0.25,1.0]]")


def test_job_dirname_is_safe_short_and_unique():
    from flexilc.config.schema import job_dirname
    assert job_dirname("learner=pd_q_first,seed=3") == "learner=pd_q_first,seed=3"
    assert job_dirname("") == "defaults"
    assert job_dirname("plant.path=/a/b c,reference.q0=[1,2]") == "plant.path=-a-b-c,reference.q0=-1,2-"
    long_a, long_b = "x=" + "a" * 200, "x=" + "a" * 199 + "b"
    assert len(job_dirname(long_a)) == 80 and job_dirname(long_a) != job_dirname(long_b)

"""The builders' value checks: the learner keys a learner ignores, and the sweep's cheap check
(`check_run`) refusing exactly what a run's build refuses."""

from pathlib import Path

import pytest

from flexilc.config.build import check_run
from flexilc.config.compose import CONFIG_DIR, compose_config
from flexilc.errors import ConfigError
from flexilc.experiment.experiment import Experiment

SHIPPED = [f"learner={p.stem}" for p in sorted((Path(CONFIG_DIR) / "learner").glob("*.yaml"))] + [
    f"experiment={p.stem}" for p in sorted((Path(CONFIG_DIR) / "experiment").glob("*.yaml"))
    if "norm_optimal" in p.stem or "gradient" in p.stem]


@pytest.mark.parametrize("choice", SHIPPED)
def test_no_shipped_learner_or_model_based_preset_sets_a_key_its_learner_ignores(choice):
    assert not [w for w in Experiment.from_config(compose_config([choice])).warnings if "ignores" in w]


@pytest.mark.parametrize("overrides,ignored", [
    (["learner=norm_optimal", "learner.B=[1]"], "learner.B"),
    (["learner=pd_q_first", "learner.kind=gradient"], "learner.B, learner.error, learner.lead"),
    (["learner=gradient", "learner.w_dv=[1e-6]"], "learner.w_dv"),       # norm-optimal's weight
    (["learner=first_order", "learner.w_e=[2.0]"], "learner.w_e"),       # a model-based learner's weight
    (["learner=first_order", "+learner.params.gain=3"], "learner.params"),  # a _target_ class's
])
def test_a_key_the_chosen_learner_ignores_is_named_in_a_warning(overrides, ignored):
    warnings = Experiment.from_config(compose_config(overrides)).warnings
    assert len(warnings) == 1 and f"ignores {ignored} (it reads " in warnings[0], warnings


def test_a_target_class_reads_its_params_only_and_gets_no_warning():
    """Named on top of the default learner group (third_order's order, A and B), as the README shows."""
    exp = Experiment.from_config(compose_config(["learner._target_=tests.cli.test_custom_learner.PTypeOnAngle",
                                    "+learner.params.gain=3.0"]))
    assert exp.warnings == ()


@pytest.mark.parametrize("overrides", [
    ["trials=0"], ["seed=-1"], ["sim.dt=1"], ["sim.T=3.0005"], ["sim.q_bound=0"], ["sim.dt=1e-9"],
    ["reference.q_final=[90,45]"], ["reference.amplitude=[40,0]"], ["scenario.delta=[1,2,3]"],
    ["+scenario.plant_factors.m3=2"], ["plant=planar_chain", "plant.m=[1.0,0.8,0.4]"], ["plant.K=[1000,-5]"],
    ["learner=pd_q_first", "learner.q_filter.cutoff_hz=600"], ["learner.lead=100000"], ["learner.order=2"],
    ["learner.kind=newton"], ["feedback.law=pid"],
])
def test_the_sweeps_check_refuses_what_the_build_refuses_with_the_same_words(overrides):
    cfg = compose_config(overrides)
    with pytest.raises(ConfigError) as built:
        Experiment.from_config(cfg)
    with pytest.raises(ConfigError) as checked:
        check_run(cfg, {})
    assert str(checked.value) == str(built.value)

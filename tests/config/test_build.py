"""The builders' value checks: the learner keys a learner ignores, and the sweep's cheap check
(`check_run`) refusing exactly what a run's build refuses."""

from pathlib import Path

import pytest
from omegaconf import OmegaConf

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


def damped_pd(kp, kd, n):
    """A feedback law of this module's: motor-side PD without the reference's velocity feed-forward."""
    from flexilc.sim.feedback import LinearFeedback, motor_pd
    gains = motor_pd(kp, kd, n=n).gains.copy()
    gains[2] = 0.0
    return LinearFeedback(gains=gains, name="damped_pd")


def plugin_dir(tmp_path, group: str, name: str, text: str) -> str:
    """``tmp_path`` as a config directory holding ``<group>/<name>.yaml``; the override that puts it on Hydra's search path."""
    (tmp_path / group).mkdir(exist_ok=True)
    (tmp_path / group / f"{name}.yaml").write_text(text)
    return f"hydra.searchpath=[file://{tmp_path}]"


def test_a_feedback_law_of_ones_own_is_built_from_its_yaml(tmp_path):
    """Named by `_target_`, called with its keys and the number of joints; `gravity_compensation` stays the build's."""
    path = plugin_dir(tmp_path, "feedback", "damped", f"_target_: {__name__}.damped_pd\nkp: [500.0]\nkd: [100.0]\n"
                                                      "gravity_compensation: true\n")
    exp = Experiment.from_overrides(path, "feedback=damped")
    assert exp.loop.feedback.name == "damped_pd" and exp.loop.feedback.gains[:, 0].tolist() == [0, 500, 0, 0, 100]
    assert exp.loop.feedforward is not None  # the nominal model's gravity, as for a shipped law
    with pytest.raises(ConfigError, match=r"^feedback.kp is required by feedback._target_=tests.config.test_build.damped_pd$"):
        Experiment.from_overrides(path, "feedback=damped", "~feedback.kp")
    unknown = r"^feedback.kq is not a parameter of feedback._target_=\S+damped_pd \(its parameters: kp, kd\)"
    with pytest.raises(ConfigError, match=unknown):
        Experiment.from_overrides(path, "feedback=damped", "+feedback.kq=1")
    plugin_dir(tmp_path, "feedback", "gains", "_target_: numpy.ones\nshape: [5, 2]\n")
    with pytest.raises(ConfigError, match="feedback._target_ must return a flexilc.sim.feedback.LinearFeedback, got ndarray"):
        Experiment.from_overrides(path, "feedback=gains")


def test_a_shipped_option_without_its_schema_is_built_on_it(tmp_path):
    """A YAML of a shipped kind that leaves out the schema line, and a saved run's plain config: each key it
    lacks takes the group schema's default, the keys it has their values."""
    path = plugin_dir(tmp_path, "learner", "mine", "name: mine\nkind: norm_optimal\nw_dv: [1.0e-6]\n")
    learner = Experiment.from_overrides(path, "learner=mine").learner
    assert learner.w_dv.tolist() == [1e-6, 1e-6] and learner.w_e.tolist() == [1.0, 1.0] and learner.linearize == "every_trial"
    cfg = compose_config(["learner=pd_q_third", "plant=planar_chain"])
    saved = OmegaConf.create(OmegaConf.to_container(cfg))  # as .hydra/config.yaml reads back: no schema
    built, again = Experiment.from_config(cfg), Experiment.from_config(saved)
    assert again.learner.lead == built.learner.lead == 155 and again.learner.B.tolist() == built.learner.B.tolist()
    assert again.loop.plant.kernel_params().tolist() == built.loop.plant.kernel_params().tolist()


def test_a_build_cache_builds_the_loops_once_per_config_and_gives_what_a_build_without_it_gives(monkeypatch):
    """Jobs that differ in the seed or the learner's gains share the plant, the loops and their reports; each gets
    a learner of its own and reports it may change; a changed plant, or more configs than the cache holds, build again."""
    from flexilc.config import build
    real, calls = build.feasibility, []
    monkeypatch.setattr(build, "feasibility", lambda loop: calls.append(1) or real(loop))
    cache = build.BuildCache(size=2)
    overrides = [["learner=pd_q_first", "scenario=disturbance", "seed=3"], ["learner=pd_q_first", "scenario=disturbance",
                                                                           "seed=4", "learner.B=[30]"]]
    cached = [Experiment.from_config(compose_config(o), cache) for o in overrides]
    assert len(calls) == 1 and cached[0].loop is cached[1].loop and cached[0].learner is not cached[1].learner
    for exp, o in zip(cached, overrides, strict=True):
        alone = Experiment.from_config(compose_config(o))
        assert (exp.warnings, exp.feasibility, exp.feedback_check, exp.keys, exp.learner.B.tolist()) == (
            alone.warnings, alone.feasibility, alone.feedback_check, alone.keys, alone.learner.B.tolist())
    cached[0].feedback_check["ok"] = "changed"
    calls.clear()
    assert Experiment.from_config(compose_config(overrides[0]), cache).feedback_check["ok"] is True and not calls
    for plant in ("plant.K=[900,900]", "plant.K=[800,800]"):
        Experiment.from_config(compose_config([*overrides[0], plant]), cache)
    Experiment.from_config(compose_config(overrides[0]), cache)  # pushed out by the two plants: built again
    assert len(calls) == 3


def test_a_build_cache_still_refuses_a_bad_seed_trial_count_or_learner_value():
    from flexilc.config.build import BuildCache
    cache = BuildCache()
    Experiment.from_config(compose_config(["learner=pd_q_first"]), cache)
    for bad, words in [("seed=-1", "seed must be ≥ 0"), ("trials=0", "trials must be ≥ 1"),
                       ("learner.lead=100000", "learner.lead must be in")]:
        with pytest.raises(ConfigError, match=words):
            Experiment.from_config(compose_config(["learner=pd_q_first", bad]), cache)

"""`flexilc tune`: a real (small) Optuna study on the disturbance scenario, resumed from its storage,
whose preset composes and reproduces the best run."""

import json

import optuna
import pytest
from omegaconf import OmegaConf
from optuna.storages import JournalStorage
from optuna.storages.journal import JournalFileBackend

from flexilc.apps.tune import STARTUP_TRIALS, Scorer, load_spec, shipped, suggest, tune, write_preset
from flexilc.config.compose import compose_config
from flexilc.errors import ConfigError
from flexilc.experiment.experiment import Experiment
from tests.helpers.cli import cli_result

NAME = "pd_q_first_disturbance"


@pytest.mark.e2e  # the preset run through flexilc run's entry point
def test_a_study_resumes_and_its_preset_reproduces_the_best_run(capsys, tmp_path):
    """A real study, then its preset run through the CLI."""
    storage = f"sqlite:///{tmp_path / 'study.db'}"
    presets = tmp_path / "search" / "experiment"
    first = tune(NAME, budget=3, storage=storage, preset_dir=presets)
    assert (first.runs, first.new_runs) == (3, 3)
    # the first run is the shipped preset's values, so the best is never worse than what ships
    assert first.best_value <= first.baseline
    again = tune(NAME, budget=5, storage=storage, preset_dir=presets)
    assert (again.runs, again.new_runs) == (5, 2) and again.best_value <= first.best_value

    preset = OmegaConf.load(again.preset)
    assert preset.learner.name == "pd_q_first_tuned"
    spec, best = load_spec(NAME), again.best_overrides  # the preset as written from the best overrides composed afresh
    fresh = write_preset(spec, compose_config([*spec.run, *best]), best, again.best_value, again.baseline, again.runs,
                         storage, tmp_path / "fresh")
    assert fresh.read_text() == again.preset.read_text()
    mine = again.preset.rename(presets / "tuned_in_this_test.yaml")  # experiments/ ships one of the same name
    res = cli_result(capsys, "run", f"hydra.searchpath=[file://{tmp_path / 'search'}]", f"experiment={mine.stem}",
                     "trials=10", "output.rerun=false", f"hydra.run.dir={tmp_path / 'run'}")
    assert res.returncode == 0, res.stderr
    info = json.loads((tmp_path / "run" / "run.json").read_text())
    assert info["learner"] == "pd_q_first_tuned" and info["scenario"] == "disturbance"
    assert max(info["max_abs_e_q_last"]) == pytest.approx(again.best_value, rel=1e-12)


def one_by_one(trial, spec) -> float:
    """The objective as a study evaluates it without flexilc's batches: each run composed from its overrides."""
    overrides = suggest(trial, spec)
    worst = 0.0
    for seed in spec.seeds:
        history = Experiment.from_overrides(*spec.run, *overrides, f"trials={spec.trial}", f"seed={seed}").run()
        if history.status == "diverged" or history.n_trials < spec.trial:
            return spec.diverged
        worst = max(worst, float(history.max_abs("e_q")[-1].max()))
    return worst


@pytest.mark.e2e  # two real studies, flexilc tune's (batched) and Optuna's optimize() one run at a time
def test_the_batched_study_is_the_one_by_one_study(tmp_path, monkeypatch):
    """Its start-up runs as one batch, its sets composed once: every trial's parameters and value, and so the best,
    are those of Optuna's optimize() on the one-by-one objective for the same sampler seed, a resumed session
    included; the journal file in outputs/tune holds them all."""
    monkeypatch.chdir(tmp_path)
    spec = load_spec(NAME)
    first = tune(NAME, budget=STARTUP_TRIALS + 1, preset_dir=tmp_path / "presets")
    again = tune(NAME, budget=STARTUP_TRIALS + 2, preset_dir=tmp_path / "presets")
    assert (first.new_runs, again.new_runs, again.runs) == (STARTUP_TRIALS + 1, 1, STARTUP_TRIALS + 2)
    storage = optuna.storages.InMemoryStorage()
    for budget in (STARTUP_TRIALS + 1, 1):  # two sessions, each with a new sampler, as two commands
        sampler = optuna.samplers.TPESampler(seed=spec.sampler_seed)
        reference = optuna.create_study(study_name=NAME, storage=storage, load_if_exists=True, sampler=sampler)
        if not reference.trials:
            reference.enqueue_trial(shipped(spec, compose_config(list(spec.run))))
        reference.optimize(lambda trial: one_by_one(trial, spec), n_trials=budget)
    saved = optuna.load_study(study_name=NAME, storage=JournalStorage(JournalFileBackend(f"outputs/tune/{NAME}.log")))
    assert [(t.number, t.params, t.value) for t in saved.trials] == [(t.number, t.params, t.value) for t in reference.trials]
    assert again.best_value == reference.best_value and again.storage == f"outputs/tune/{NAME}.log"
    assert len({t.value for t in saved.trials}) > 2  # the parameter sets differ


def test_an_interrupted_study_keeps_its_finished_runs_in_the_journal(tmp_path, monkeypatch):
    """Ctrl-C after the third run: the finished runs are written, the rest of their batch ends failed, and the
    next session resumes from them."""
    monkeypatch.chdir(tmp_path)

    def interrupt(number, value, best):
        if number == 3:
            raise KeyboardInterrupt
    with pytest.raises(KeyboardInterrupt):
        tune(NAME, budget=STARTUP_TRIALS, preset_dir=tmp_path, on_run=interrupt)
    saved = optuna.load_study(study_name=NAME, storage=JournalStorage(JournalFileBackend(f"outputs/tune/{NAME}.log")))
    states = [t.state.name for t in saved.trials]
    assert states == ["COMPLETE"] * 3 + ["FAIL"] * (STARTUP_TRIALS - 3)
    assert tune(NAME, budget=4, preset_dir=tmp_path).new_runs == 1


def test_a_diverging_parameter_set_scores_the_penalty():
    spec = load_spec(NAME)
    score, ended = Scorer(spec).score(["learner.B.0=5000", "learner.lead=0"])
    assert score == spec.diverged and ended.startswith("diverged")


def test_bad_studies_are_one_clear_error(tmp_path, monkeypatch):
    with pytest.raises(ConfigError, match="no tuning study 'nope'.*known: pd_q_first_disturbance"):
        load_spec("nope")
    import flexilc.apps.tune as t
    monkeypatch.setattr(t, "TUNE_DIR", tmp_path)
    (tmp_path / "typo.yaml").write_text("run: [learner=pd_q_first]\nparms: {}\n")
    with pytest.raises(ConfigError, match="parms"):
        load_spec("typo")
    (tmp_path / "range.yaml").write_text("run: [learner=pd_q_first]\nparams: {learner.B.0: {low: 0, high: 5, log: true}}\n")
    with pytest.raises(ConfigError, match="learner.B.0 needs low < high"):
        load_spec("range")

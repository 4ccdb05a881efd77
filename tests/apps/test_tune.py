"""`flexilc tune`: a real (small) Optuna study on the disturbance scenario, resumed from its storage,
whose preset composes and reproduces the best run."""

import json

import pytest
from omegaconf import OmegaConf

from flexilc.apps.tune import load_spec, objective, tune
from flexilc.errors import ConfigError
from tests.helpers.cli import cli_result


def test_a_study_resumes_and_its_preset_reproduces_the_best_run(capsys, tmp_path):
    """A real study, then its preset run through the CLI."""
    storage = f"sqlite:///{tmp_path / 'study.db'}"
    presets = tmp_path / "search" / "experiment"
    first = tune("pd_q_first_disturbance", budget=3, storage=storage, preset_dir=presets)
    assert (first.runs, first.new_runs) == (3, 3)
    # the first run is the shipped preset's values, so the best is never worse than what ships
    assert first.best_value <= first.baseline
    again = tune("pd_q_first_disturbance", budget=5, storage=storage, preset_dir=presets)
    assert (again.runs, again.new_runs) == (5, 2) and again.best_value <= first.best_value

    preset = OmegaConf.load(again.preset)
    assert preset.learner.name == "pd_q_first_tuned"
    mine = again.preset.rename(presets / "tuned_in_this_test.yaml")  # experiments/ ships one of the same name
    res = cli_result(capsys, "run", f"hydra.searchpath=[file://{tmp_path / 'search'}]", f"experiment={mine.stem}",
                     "trials=10", "output.rerun=false", f"hydra.run.dir={tmp_path / 'run'}")
    assert res.returncode == 0, res.stderr
    info = json.loads((tmp_path / "run" / "run.json").read_text())
    assert info["learner"] == "pd_q_first_tuned" and info["scenario"] == "disturbance"
    assert max(info["max_abs_e_q_last"]) == pytest.approx(again.best_value, rel=1e-12)


def test_a_diverging_parameter_set_scores_the_penalty():
    spec = load_spec("pd_q_first_disturbance")
    score, ended = objective(["learner.B.0=5000", "learner.lead=0"], spec)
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

"""`hydra/sweeper=flexilc`: checks every job's overrides before any job runs, composing only one job
per distinct set of config-group choices."""

import dataclasses
from pathlib import Path

from hydra._internal.config_loader_impl import ConfigLoaderImpl
from hydra._internal.core_plugins.basic_sweeper import BasicSweeperConf
from omegaconf import OmegaConf

from flexilc.config.compose import CONFIG_DIR
from hydra_plugins.flexilc_sweeper.flexilc_sweeper import FlexilcSweeper
from tests.conftest import cli

QUIET = ["trials=1", "output.rerun=false", "output.histories=summary", "output.progress=never"]


def test_one_composition_per_group_choice_then_one_per_job(tmp_path, capsys, monkeypatch):
    calls = []
    original = ConfigLoaderImpl.load_sweep_config
    monkeypatch.setattr(ConfigLoaderImpl, "load_sweep_config",
                        lambda self, *a, **k: calls.append(1) or original(self, *a, **k))
    code, err = cli(capsys, "run", "-m", "learner=first_order,pd_q_first", "seed=0,1,2", *QUIET,
                    f"hydra.sweep.dir={tmp_path}")
    assert code == 0, err
    assert "6 jobs: 6 complete" in err
    assert len(calls) == 2 + 6  # the check: one per learner; the launcher: one per job


def test_a_bad_value_in_any_job_stops_the_sweep_before_it_starts(tmp_path, capsys):
    code, err = cli(capsys, "run", "-m", "learner=first_order,pd_q_first", "seed=0,1,x", *QUIET,
                    f"hydra.sweep.dir={tmp_path}")
    assert code == 2
    assert "seed=x" in err and len(err.strip().splitlines()) == 1
    assert not [p for p in tmp_path.iterdir() if p.is_dir()]  # no job started


def test_a_misspelt_key_or_option_stops_the_sweep(tmp_path, capsys):
    code, err = cli(capsys, "run", "-m", "learner=first_order,pd_q_frist", *QUIET, f"hydra.sweep.dir={tmp_path}")
    assert code == 2 and "pd_q_frist" in err
    code, err = cli(capsys, "run", "-m", "learner=first_order", "learner.ordr=1,2", *QUIET, f"hydra.sweep.dir={tmp_path}")
    assert code == 2 and "learner.ordr" in err and "did you mean `learner.order`?" in err
    assert not [p for p in tmp_path.iterdir() if p.is_dir()]


def test_the_sweeper_node_has_the_basic_sweepers_keys():
    node = OmegaConf.load(Path(CONFIG_DIR) / "hydra" / "sweeper" / "flexilc.yaml")
    assert set(node) == {f.name for f in dataclasses.fields(BasicSweeperConf)}
    assert node._target_ == f"{FlexilcSweeper.__module__}.{FlexilcSweeper.__name__}"

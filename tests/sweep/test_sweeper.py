"""`hydra/sweeper=flexilc`: checks every job's overrides before any job runs, composing only one job
per distinct set of config-group choices."""

import dataclasses
from pathlib import Path

import pytest
from hydra._internal.config_loader_impl import ConfigLoaderImpl
from hydra._internal.core_plugins.basic_sweeper import BasicSweeperConf
from omegaconf import OmegaConf

from flexilc.config.compose import CONFIG_DIR
from hydra_plugins.flexilc_sweeper.flexilc_sweeper import FlexilcSweeper
from tests.helpers.cli import cli

QUIET = ["trials=1", "output.rerun=false", "output.histories=summary", "output.progress=never"]


@pytest.mark.e2e  # a real 6-job sweep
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


@pytest.mark.e2e  # a sweep through flexilc run's entry point
def test_a_bad_value_in_any_job_stops_the_sweep_before_it_starts(tmp_path, capsys):
    code, err = cli(capsys, "run", "-m", "learner=first_order,pd_q_first", "seed=0,1,x", *QUIET,
                    f"hydra.sweep.dir={tmp_path}")
    assert code == 2
    assert "seed=x" in err and len(err.strip().splitlines()) == 1
    assert not [p for p in tmp_path.iterdir() if p.is_dir()]  # no job started


@pytest.mark.e2e  # a sweep through flexilc run's entry point
@pytest.mark.parametrize("batch", [None, 1])
def test_a_value_that_only_the_build_refuses_stops_the_sweep_before_it_starts(tmp_path, capsys, batch):
    """trials=0 has the right type; flexilc's own checks refuse it, in job 1 (of the second batch of one)."""
    code, err = cli(capsys, "run", "-m", "trials=1,0", *QUIET[1:], f"hydra.sweeper.max_batch_size={batch or 'null'}",
                    f"hydra.sweep.dir={tmp_path}")
    assert code == 2 and err.strip().splitlines() == [
        "flexilc: error: job 1 (trials=0 output.rerun=False output.histories=summary output.progress=never): "
        "trials must be ≥ 1, got 0"]
    assert not [p for p in tmp_path.iterdir() if p.is_dir()]  # job 0 did not start either


@pytest.mark.e2e  # a sweep through flexilc run's entry point
def test_an_output_level_no_writer_knows_stops_the_sweep_before_it_starts(tmp_path, capsys):
    code, err = cli(capsys, "run", "-m", "output.histories=all,some", "trials=1", "output.rerun=false",
                    f"hydra.sweep.dir={tmp_path}")
    assert code == 2 and "job 1 (output.histories=some" in err and "got 'some'" in err, err
    assert not [p for p in tmp_path.iterdir() if p.is_dir()]


@pytest.mark.e2e  # a sweep through flexilc run's entry point
def test_every_job_is_checked_on_its_own_config(tmp_path, capsys):
    """Each job's values are applied to a fresh copy of its group choices' config: job 2's sim.T=3.0005 with
    sim.dt=0.001 is not a whole number of steps, though each value passes with the other jobs'."""
    code, err = cli(capsys, "run", "-m", "sim.T=3.0,2.0,3.0005", *QUIET, f"hydra.sweep.dir={tmp_path}")
    assert code == 2 and "job 2 (sim.T=3.0005" in err and "whole number of steps" in err, err


def test_the_check_builds_each_distinct_plant_and_step_limit_once(monkeypatch):
    import flexilc.config.build as build
    from flexilc.config.compose import compose_config
    calls = {"plant": 0, "limit": 0}
    plant, limit = build.build_plant, build.loop_step_limit
    monkeypatch.setattr(build, "build_plant", lambda cfg: calls.update(plant=calls["plant"] + 1) or plant(cfg))
    monkeypatch.setattr(build, "loop_step_limit", lambda loop: calls.update(limit=calls["limit"] + 1) or limit(loop))
    cache = {}
    for overrides in (["seed=1"], ["seed=2", "learner=pd_q_first"], ["plant.m1=0.6"], ["sim.T=2.0"]):
        build.check_run(compose_config(overrides), cache)
    assert calls == {"plant": 2, "limit": 3}  # a new plant: both; a new horizon: new poses of q_d
    with pytest.raises(build.ConfigError, match="trials must be ≥ 1"):
        build.check_run(compose_config(["trials=0"]), cache)


def test_each_jobs_config_is_the_one_hydra_composes():
    """Jobs turned into one another in place (dict values merge, as in Hydra) end as composed from scratch."""
    from hydra.core.override_parser.overrides_parser import OverridesParser

    from flexilc.config.compose import compose_config
    from hydra_plugins.flexilc_sweeper.flexilc_sweeper import JobConfigs
    parser = OverridesParser.create()
    jobs = [["scenario.plant_factors={m2:1.5}", "seed=1"], ["scenario.plant_factors={}", "seed=2"],
            ["learner.B=[0.3,0.1,0.0]", "seed=3"], ["scenario.plant_factors={m2:0.8}", "learner.B=[0.1,0.2,0.3]"]]
    configs = JobConfigs(compose_config(["scenario=disturbance"]))  # plant_factors {m2: 1.2}
    for job in jobs:
        got = OmegaConf.to_container(configs.job(parser.parse_overrides(job)))
        assert got == OmegaConf.to_container(compose_config(["scenario=disturbance", *job])), job


@pytest.mark.e2e  # a sweep through flexilc run's entry point
def test_a_misspelt_key_or_option_stops_the_sweep(tmp_path, capsys):
    code, err = cli(capsys, "run", "-m", "learner=first_order,pd_q_frist", *QUIET, f"hydra.sweep.dir={tmp_path}")
    assert code == 2 and "pd_q_frist" in err
    code, err = cli(capsys, "run", "-m", "learner=first_order", "learner.ordr=1,2", *QUIET, f"hydra.sweep.dir={tmp_path}")
    assert code == 2 and "learner.ordr" in err and "did you mean `learner.order`?" in err and "+learner.ordr" not in err
    assert not [p for p in tmp_path.iterdir() if p.is_dir()]


@pytest.mark.e2e  # a sweep through flexilc run's entry point
@pytest.mark.parametrize("launcher", [[], ["hydra/launcher=flexilc", "hydra.launcher.n_jobs=2"]], ids=["basic", "flexilc"])
def test_a_sweep_whose_jobs_fit_the_disk_one_by_one_but_not_together_is_refused(tmp_path, capsys, monkeypatch, launcher):
    """Four jobs of 2 trials keep 0.77 MB of errors.parquet each (3001 samples × 2 joints × 64 B a row): with 2 MB
    free each fits and together they do not. The sweep is refused before any job starts, in one line naming the
    jobs, the sum and the free space, whether the jobs are checked here (the basic launcher) or on the workers."""
    from flexilc.experiment import sinks

    real_usage = sinks.shutil.disk_usage
    monkeypatch.setattr(sinks.shutil, "disk_usage", lambda path: real_usage(path)._replace(free=2_000_000))
    out = tmp_path / "sweep"
    code, err = cli(capsys, "run", "-m", *launcher, "seed=0,1,2,3", "trials=2", "output.rerun=false",
                    "output.progress=never", f"hydra.sweep.dir={out}")
    lines = [line for line in err.strip().splitlines() if line.startswith("flexilc: error")]
    assert code == 2 and "Traceback" not in err, err
    assert lines == [f"flexilc: error: the outputs of the 4 jobs would need about 0.00286 GiB in {out} (errors.parquet "
                     "0.00286 GiB), 0.00186 GiB free; leave run.rrd out (output.rerun=false), keep fewer histories "
                     "(output.histories=last or summary), raise sim.dt or shorten sim.T"], err
    assert not out.exists() or not [p for p in out.iterdir() if p.is_dir()]
    code, err = cli(capsys, "run", "-m", *launcher, "seed=0,1", "trials=2", "output.rerun=false",
                    "output.progress=never", f"hydra.sweep.dir={tmp_path / 'two'}")
    assert code == 0 and "2 jobs: 2 complete" in err, err  # 1.5 MB: two of them fit


def test_the_sweeper_node_has_the_basic_sweepers_keys():
    node = OmegaConf.load(Path(CONFIG_DIR) / "hydra" / "sweeper" / "flexilc.yaml")
    assert set(node) == {f.name for f in dataclasses.fields(BasicSweeperConf)}
    assert node._target_ == f"{FlexilcSweeper.__module__}.{FlexilcSweeper.__name__}"

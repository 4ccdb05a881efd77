"""The job behind ``flexilc run``: build the experiment from config, run it, write its outputs."""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig

from flexilc.cli.progress import progress
from flexilc.cli.signals import StopRequest
from flexilc.errors import ConfigError, DivergenceError, Interrupted
from flexilc.io.runinfo import RUN_FILE, read_run_info, write_run_info

if TYPE_CHECKING:
    from flexilc.driver import RunStatus


def execute(cfg: DictConfig, out_dir: Path, job: dict | None = None) -> tuple[RunStatus, dict]:
    """Run the experiment of ``cfg``, streaming its outputs into ``out_dir``.

    ``job`` (Hydra's job number and overrides) is kept in run.json. Returns how it ended and the
    run.json content. Raises ConfigError for bad values; run.json is written in every case.
    """
    from flexilc.config.build import run_keys  # the numeric core, imported where a job runs
    from flexilc.experiment import Experiment

    out_dir.mkdir(parents=True, exist_ok=True)
    if (out_dir / RUN_FILE).exists():
        raise ConfigError(f"{out_dir} holds another run's results ({RUN_FILE}); choose another hydra.run.dir")
    started = time.perf_counter()
    where = {**run_keys(cfg), "output_dir": str(out_dir), "job": job}
    write_run_info(out_dir, {"status": "running", **where, "pid": os.getpid()})
    try:
        exp = Experiment.from_config(cfg)
    except ConfigError as exc:
        write_run_info(out_dir, {"status": "failed", **where, "error": str(exc),
                                 "wall_time_s": round(time.perf_counter() - started, 3)})
        raise
    for message in exp.warnings:
        print(f"flexilc: warning: {message}", file=sys.stderr)
    with StopRequest() as stop:  # a signal ends the run after the current trial; the writes complete
        try:
            with progress(exp.trials, f"{exp.keys['learner']}/{exp.keys['scenario']}", cfg.output.progress) as bar:
                outcome = exp.run_to(out_dir, rerun=cfg.output.rerun, histories=cfg.output.histories,
                                     on_trial=lambda k: bar.update(), should_stop=stop, job=job)
        except Exception as exc:  # the outputs were dropped; say so instead of leaving `running`
            write_run_info(out_dir, {"status": "failed", **where,
                                     "error": f"{type(exc).__name__}: {exc}",
                                     "wall_time_s": round(time.perf_counter() - started, 3)})
            raise
        info = read_run_info(out_dir)  # complete; add what is known only now
        info.update(wall_time_s=round(time.perf_counter() - started, 3), signal=stop.name or None)
        write_run_info(out_dir, info)
    if outcome.status == "interrupted":
        raise Interrupted(f"{stop.name}: stopped after {outcome.trials_completed} of {exp.trials} trials, "
                          f"which are written to {out_dir}")
    return outcome, info


def refuse_used_run_dir(args: list[str]) -> None:
    """Refuse ``hydra.run.dir=DIR`` when DIR holds another run, before Hydra writes its snapshot there."""
    if {"-m", "--multirun"} & set(args):
        return
    for arg in args:
        key, _, value = arg.partition("=")
        if key.lstrip("+~") == "hydra.run.dir" and (Path(value) / RUN_FILE).exists():
            raise ConfigError(f"hydra.run.dir={value} holds another run's results ({RUN_FILE}); choose another directory")


def run_task(cfg: DictConfig) -> dict:
    """Hydra task function of ``flexilc run``."""
    hydra = HydraConfig.get()
    out_dir = Path(hydra.runtime.output_dir)
    outcome, info = execute(cfg, out_dir, job={"num": hydra.job.get("num"), "overrides": list(hydra.overrides.task)})
    if outcome.status == "diverged":
        raise DivergenceError(outcome.diverged_trial, outcome.diverged_t,
                              f"{outcome.diverged_reason}; {outcome.trials_completed} finished trials kept in {out_dir}")
    K = outcome.trials_completed
    m = np.array(info["max_abs_e_q_last"])
    print(f"flexilc: {info['learner']}/{info['scenario']}: {K} trials complete, "
          f"max|e_q| at trial {K} = {np.array2string(m, precision=4)} rad -> {out_dir}")
    return info

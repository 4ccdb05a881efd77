"""The job behind ``flexilc run``: build the experiment from config, run it, write its outputs."""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path

import numpy as np
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig

from flexilc.cli.progress import progress
from flexilc.cli.signals import StopRequest
from flexilc.driver import RunStatus
from flexilc.errors import ConfigError, DivergenceError, Interrupted
from flexilc.experiment import Experiment
from flexilc.io.runinfo import RUN_FILE, read_run_info, write_run_info


def execute(cfg: DictConfig, out_dir: Path) -> tuple[RunStatus, dict]:
    """Run the experiment of ``cfg``, streaming its outputs into ``out_dir``.

    Returns how it ended and the run.json content. Raises ConfigError for bad values;
    run.json is written in every case.
    """
    out_dir.mkdir(parents=True, exist_ok=True)
    if (out_dir / RUN_FILE).exists():
        raise ConfigError(f"{out_dir} holds another run's results ({RUN_FILE}); choose another hydra.run.dir")
    started = time.perf_counter()
    write_run_info(out_dir, {"status": "running", "output_dir": str(out_dir), "pid": os.getpid()})
    try:
        exp = Experiment.from_config(cfg)
    except ConfigError as exc:
        write_run_info(out_dir, {"status": "failed", "output_dir": str(out_dir), "error": str(exc),
                                 "wall_time_s": round(time.perf_counter() - started, 3)})
        raise
    for message in exp.warnings:
        print(f"flexilc: warning: {message}", file=sys.stderr)
    with StopRequest() as stop:  # a signal ends the run after the current trial; the writes complete
        try:
            with progress(exp.trials, f"{exp.keys['learner']}/{exp.keys['scenario']}", cfg.output.progress) as bar:
                outcome = exp.run_to(out_dir, rerun=cfg.output.rerun, on_trial=lambda k: bar.update(), should_stop=stop)
        except Exception as exc:  # the outputs were dropped; say so instead of leaving `running`
            write_run_info(out_dir, {**exp.keys, "status": "failed", "output_dir": str(out_dir),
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
    out_dir = Path(HydraConfig.get().runtime.output_dir)
    outcome, info = execute(cfg, out_dir)
    if outcome.status == "diverged":
        raise DivergenceError(outcome.diverged_trial, outcome.diverged_t,
                              f"{outcome.diverged_reason}; {outcome.trials_completed} finished trials kept in {out_dir}")
    K = outcome.trials_completed
    m = np.array(info["max_abs_e_q_last"])
    print(f"flexilc: {info['learner']}/{info['scenario']}: {K} trials complete, "
          f"max|e_q| at trial {K} = {np.array2string(m, precision=4)} rad -> {out_dir}")
    return info

"""The job behind ``flexilc run``: build the experiment from config, run it, write its outputs."""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig

from flexilc.cli.progress import progress
from flexilc.errors import ConfigError, DivergenceError
from flexilc.experiment import Experiment
from flexilc.history import History
from flexilc.io.runinfo import read_run_info, write_run_info


def execute(cfg: DictConfig, out_dir: Path) -> tuple[History, dict]:
    """Run the experiment of ``cfg`` and write its outputs into ``out_dir``.

    Returns the history and the run.json content. Raises ConfigError for bad values;
    run.json is written in every case.
    """
    out_dir.mkdir(parents=True, exist_ok=True)
    started = time.perf_counter()
    try:
        exp = Experiment.from_config(cfg)
    except ConfigError as exc:
        write_run_info(out_dir, {"status": "failed", "output_dir": str(out_dir), "error": str(exc),
                                 "wall_time_s": round(time.perf_counter() - started, 3)})
        raise
    for message in exp.warnings:
        print(f"flexilc: warning: {message}", file=sys.stderr)
    with progress(exp.trials, f"{exp.keys['learner']}/{exp.keys['scenario']}", cfg.output.progress) as bar:
        history = exp.run(on_trial=lambda k: bar.update())
    exp.save(history, out_dir, rerun=cfg.output.rerun, wall_time_s=round(time.perf_counter() - started, 3))
    return history, read_run_info(out_dir)


def run_task(cfg: DictConfig) -> dict:
    """Hydra task function of ``flexilc run``."""
    out_dir = Path(HydraConfig.get().runtime.output_dir)
    history, info = execute(cfg, out_dir)
    if history.status == "diverged":
        raise DivergenceError(history.diverged_trial, history.diverged_t,
                              f"{history.diverged_reason}; {history.n_trials} finished trials kept in {out_dir}")
    m = np.array(info["max_abs_e_q_last"])
    print(f"flexilc: {info['learner']}/{info['scenario']}: {history.n_trials} trials complete, "
          f"max|e_q| at trial {history.n_trials} = {np.array2string(m, precision=4)} rad -> {out_dir}")
    return info

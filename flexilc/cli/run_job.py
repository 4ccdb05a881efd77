"""The job behind ``flexilc run``: build from config, drive the trials, write the outputs."""

from __future__ import annotations

import sys
import time
import warnings
from pathlib import Path

import numpy as np
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig

from flexilc.cli.progress import progress
from flexilc.config.build import build_run
from flexilc.driver import run_trials
from flexilc.errors import ConfigError, DivergenceError
from flexilc.history import History
from flexilc.io.parquet import write_history
from flexilc.io.rerun_log import write_recording
from flexilc.io.runinfo import write_run_info


def execute(cfg: DictConfig, out_dir: Path) -> tuple[History, dict]:
    """Run the experiment of ``cfg`` and write its outputs into ``out_dir``.

    Returns the history and the run.json content. Raises ConfigError for bad values;
    run.json is written in every case.
    """
    out_dir.mkdir(parents=True, exist_ok=True)
    started = time.perf_counter()
    info: dict = {"status": "failed", "output_dir": str(out_dir)}
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            setup = build_run(cfg)
        info["warnings"] = [str(w.message) for w in caught]
        for w in caught:
            print(f"flexilc: warning: {w.message}", file=sys.stderr)
        info.update(setup.keys, trials_requested=setup.trials, learner_order=setup.learner.order)
        with progress(setup.trials, f"{setup.keys['learner']}/{setup.keys['scenario']}", cfg.output.progress) as bar:
            history = run_trials(setup.loop, setup.learner, setup.scenario, setup.trials, setup.seed,
                                 on_trial=lambda k: bar.update())
        files = write_history(out_dir, history, setup.keys)
        if cfg.output.rerun:
            files.append(write_recording(out_dir, history, setup.keys).name)
        info.update(status=history.status, trials_completed=history.n_trials, files=files,
                    diverged_trial=history.diverged_trial, diverged_t=history.diverged_t,
                    diverged_reason=history.diverged_reason)
        if history.n_trials:
            info["max_abs_e_q_last"] = history.max_abs("e_q")[-1].tolist()
        return history, info
    except ConfigError as exc:
        info["error"] = str(exc)
        raise
    finally:
        info["wall_time_s"] = round(time.perf_counter() - started, 3)
        write_run_info(out_dir, info)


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

"""Where the configs live, and composition without a Hydra job (bench, tests, analysis helpers).

``flexilc run`` goes through real ``@hydra.main`` (output dirs, ``.hydra/`` snapshots,
launchers, sweepers); this compose API is for commands that need a config but no job.
"""

from __future__ import annotations

from pathlib import Path

from hydra import compose, initialize_config_dir
from omegaconf import DictConfig

import flexilc.conf
from flexilc.config.schema import register

CONFIG_DIR = str(Path(flexilc.conf.__file__).resolve().parent)
CONFIG_NAME = "config"


def compose_config(overrides: list[str] | None = None) -> DictConfig:
    """The run config for ``overrides`` (e.g. ``["learner=first_order"]``), without the hydra node."""
    register()
    with initialize_config_dir(config_dir=CONFIG_DIR, version_base="1.3", job_name="flexilc"):
        return compose(config_name=CONFIG_NAME, overrides=list(overrides or []))

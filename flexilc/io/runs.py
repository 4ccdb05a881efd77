"""Saved runs read back: a run directory holds errors.parquet, summary.parquet, run.json."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import pandas as pd
from omegaconf import OmegaConf

from flexilc.errors import ConfigError
from flexilc.io.parquet import ERRORS_FILE, read_errors, read_summary
from flexilc.io.runinfo import read_run_info


@dataclass
class SavedRun:
    """One saved run; Parquet tables are loaded on first use."""

    path: Path
    info: dict

    @property
    def learner(self) -> str:
        return self.info["learner"]

    @property
    def scenario(self) -> str:
        return self.info["scenario"]

    @cached_property
    def summary(self) -> pd.DataFrame:
        return read_summary(self.path)

    @cached_property
    def errors(self) -> pd.DataFrame:
        return read_errors(self.path)

    def config(self):
        """The composed config Hydra saved with the run (``.hydra/config.yaml``)."""
        return OmegaConf.load(self.path / ".hydra" / "config.yaml")


def find_runs(root: Path) -> list[SavedRun]:
    """Every run directory at or below ``root`` (a run dir or a sweep dir), sorted by path."""
    root = Path(root)
    if not root.exists():
        raise ConfigError(f"no such directory: {root}")
    dirs = [root] if (root / ERRORS_FILE).exists() else sorted(p.parent for p in root.rglob(ERRORS_FILE))
    if not dirs:
        raise ConfigError(f"no saved run (errors.parquet) at or below {root}")
    return [SavedRun(path=d, info=read_run_info(d)) for d in dirs]

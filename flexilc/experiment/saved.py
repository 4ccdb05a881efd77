"""Saved runs read back: a run directory holds errors.parquet, summary.parquet, run.json."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import TYPE_CHECKING

import pyarrow as pa
import pyarrow.parquet as pq
from omegaconf import OmegaConf

from flexilc.errors import ConfigError, DivergenceError
from flexilc.experiment.record import RUN_FILE, read_run_info
from flexilc.io.parquet import ERRORS_FILE, SUMMARY_FILE, read_errors, read_summary
from flexilc.io.schema import ERRORS, JOBS_FILE, SUMMARY, DamagedFileError, check_columns
from flexilc.run.outcome import DIVERGED, READABLE, status_reason

if TYPE_CHECKING:  # pandas comes with the first table read (to_pandas): a sweep's closing report reads none
    import pandas as pd


#: The columns of errors.parquet that :attr:`SavedRun.e_q` reads.
E_Q_COLUMNS = ("trial", "joint", "t", "e_q")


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

    @property
    def histories(self) -> str:
        """Which trials errors.parquet holds: ``all``, ``last`` or ``summary`` (no errors.parquet)."""
        return self.info.get("histories", "all")

    @cached_property
    def errors(self) -> pd.DataFrame:
        """errors.parquet, every column."""
        self._check_errors()
        return read_errors(self.path)

    @cached_property
    def e_q(self) -> pd.DataFrame:
        """e_q(t) of every kept trial and joint (:data:`E_Q_COLUMNS` of errors.parquet), what the figures and the
        report read: those columns alone (under a third of the whole table's reading time), or taken from :attr:`errors` when
        that is loaded."""
        if "errors" in self.__dict__:
            return self.errors[list(E_Q_COLUMNS)]
        self._check_errors()
        return read_errors(self.path, E_Q_COLUMNS)

    def _check_errors(self) -> None:
        if self.histories == "summary":
            raise ConfigError(f"{self.path} was run with output.histories=summary: it has no errors.parquet")

    def config(self):
        """The composed config Hydra saved with the run (``.hydra/config.yaml``)."""
        return OmegaConf.load(self.path / ".hydra" / "config.yaml")


#: The Parquet files of a run, and their declared columns.
KINDS = {SUMMARY_FILE: SUMMARY, ERRORS_FILE: ERRORS}


def check_run(path: Path) -> tuple[SavedRun | None, str]:
    """(run, "") for a complete, readable run directory, else (None, why it is skipped).

    Readable: run.json says complete or diverged with a finished trial, and each Parquet file
    opens with the columns :mod:`flexilc.io.schema` declares (only its footer is read).
    """
    try:
        info = read_run_info(path)
    except FileNotFoundError:
        return None, f"no {RUN_FILE} (not a flexilc run, or killed before it started)"
    except (OSError, ValueError) as exc:
        return None, f"unreadable {RUN_FILE} ({' '.join(str(exc).split())[:80]})"
    if not isinstance(info, dict) or "status" not in info:
        return None, f"{RUN_FILE} is not a flexilc run record"
    status = info["status"]
    if status not in READABLE:
        return None, f"status {status}: {status_reason(info)}"
    if not info.get("trials_completed"):
        return None, f"status {status} with no finished trial ({info.get('diverged_reason') or 'nothing to show'})"
    for name in KINDS if info.get("histories", "all") != "summary" else (SUMMARY_FILE,):
        try:
            schema = pq.read_schema(path / name)
        except FileNotFoundError:
            return None, f"{name} is missing although {RUN_FILE} says {status}"
        except (OSError, pa.ArrowException) as exc:
            return None, f"{name} is not readable Parquet ({' '.join(str(exc).split())[:80]})"
        try:
            check_columns(path / name, KINDS[name], schema)
        except DamagedFileError as exc:
            return None, f"{name}: {exc.problem}"
    return SavedRun(path=path, info=info), ""


def scan_runs(root: Path) -> tuple[list[SavedRun], list[tuple[Path, str]]]:
    """Every readable run at or below ``root`` (a run dir or a sweep dir), sorted by path, and
    the skipped directories with the reason, one per directory that looks like a run."""
    root = Path(root)
    if not root.is_dir():
        raise ConfigError(f"no such directory: {root}")
    markers = (RUN_FILE, ERRORS_FILE, ".hydra")
    if any((root / m).exists() for m in markers):
        dirs = [root]
    else:
        dirs = sorted({p.parent for m in markers for p in root.rglob(m)} - {p.parent for p in root.rglob(JOBS_FILE)})
    runs, skipped = [], []
    for d in dirs:
        run, why = check_run(d)
        if run is not None:
            runs.append(run)
        else:
            skipped.append((d, why))
    return runs, skipped


def find_runs(root: Path, report=None) -> list[SavedRun]:
    """The readable runs of :func:`scan_runs`; each skipped directory is passed to ``report(path, why)``
    when some run is readable (otherwise the error names the first skipped one).

    Raises
    ------
    ConfigError
        If no readable run is there.
    DivergenceError
        If the only runs there diverged in their first trial (exit status 3, as for the run).
    """
    runs, skipped = scan_runs(root)
    for path, why in skipped if runs and report is not None else ():  # with none readable, the error says why
        report(path, why)
    if not runs and skipped and all(why.startswith(f"status {DIVERGED}") for _, why in skipped):
        info = read_run_info(skipped[0][0])
        raise DivergenceError(info.get("diverged_trial") or 1, info.get("diverged_t") or 0.0,
                              f"{info.get('diverged_reason')}; no finished trial to draw in {root}")
    if not runs:
        detail = f"; skipped {len(skipped)}: {skipped[0][1]}" if skipped else ""
        raise ConfigError(f"no complete saved run at or below {root}{detail}")
    return runs

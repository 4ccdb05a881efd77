"""run.json: what ran, how it ended, with which versions; :class:`RunRecord` is its one writer.

A run's record is written twice: ``running`` when the run starts (:meth:`RunRecord.start`, by
``flexilc run``), then once with the final status and everything known then, the wall time
included (:meth:`RunRecord.finish` or :meth:`RunRecord.fail`). A failure after that final write
(the write itself failing, say) writes it once more, as ``failed``. The status names and the words
for them are :mod:`flexilc.run.outcome`'s.
"""

from __future__ import annotations

import json
import os
import platform
import subprocess
import time
from collections.abc import Callable
from functools import lru_cache
from importlib import metadata
from pathlib import Path

from flexilc.io.atomic import atomic_path
from flexilc.run.outcome import FAILED, RUNNING, Outcome

RUN_FILE = "run.json"
_DEPENDENCIES = ("numpy", "scipy", "numba", "pandas", "pyarrow", "hydra-core", "omegaconf", "rerun-sdk",
                 "matplotlib", "typer")


@lru_cache(maxsize=1)
def versions() -> dict:
    """Versions of Python, flexilc and its main dependencies."""
    out = {"python": platform.python_version()}
    for name in ("flexilc", *_DEPENDENCIES):
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = None
    return out


@lru_cache(maxsize=1)
def git_commit() -> str | None:
    """The commit of the flexilc source tree, when it is a git checkout."""
    src = Path(__file__).resolve().parents[2]
    try:
        res = subprocess.run(["git", "-C", str(src), "rev-parse", "HEAD"], capture_output=True, text=True, timeout=5)
    except (OSError, subprocess.TimeoutExpired):
        return None
    return res.stdout.strip() or None if res.returncode == 0 else None


def write_run_info(out_dir: Path, info: dict) -> Path:
    """Write ``info`` plus versions and commit to run.json in ``out_dir``."""
    path = Path(out_dir) / RUN_FILE
    payload = {**info, "versions": dict(versions()), "git_commit": git_commit()}
    with atomic_path(path) as tmp:
        tmp.write_text(json.dumps(payload, indent=2, default=str) + "\n")
    return path


def read_run_info(run_dir: Path) -> dict:
    """run.json of ``run_dir`` as written (FileNotFoundError when there is none, ValueError when it is not JSON)."""
    return json.loads((Path(run_dir) / RUN_FILE).read_text())


class RunRecord:
    """run.json of one run directory, written through this object only.

    Parameters
    ----------
    out_dir : Path
        The run directory.
    signal : callable, optional
        Asked at the final write for the name of the signal that stopped the run (None if none came):
        ``flexilc run`` passes its :class:`~flexilc.cli.signals.StopRequest`'s.
    **fields
        What is known when the run starts (run keys, ``output_dir``, ``job``); every write holds them.

    Attributes
    ----------
    final : dict or None
        The final record, once written.
    """

    def __init__(self, out_dir: Path, signal: Callable[[], str | None] | None = None, **fields):
        self.out_dir, self.signal, self.fields = Path(out_dir), signal, fields
        self.final: dict | None = None
        self._started: float | None = None

    def start(self) -> None:
        """Write ``status: running`` with the process id, and start the wall clock of ``wall_time_s``."""
        self._started = time.perf_counter()
        write_run_info(self.out_dir, {"status": RUNNING, **self.fields, "pid": os.getpid()})

    def finish(self, outcome: Outcome, **fields) -> dict:
        """Write the final record: ``outcome`` (status, divergence), the start's fields, ``fields``, the wall
        time (s, since :meth:`start`, when it was called) and the signal; returns it."""
        return self._write({**outcome.fields(), **fields})

    def fail(self, error: str) -> dict:
        """Write the final record of a run that stopped on ``error`` (``status: failed``); returns it."""
        return self._write({"status": FAILED, "error": error})

    def _write(self, fields: dict) -> dict:
        record = {**self.fields, **fields}
        if self._started is not None:
            record["wall_time_s"] = round(time.perf_counter() - self._started, 3)
        if self.signal is not None:
            record["signal"] = self.signal()
        write_run_info(self.out_dir, record)
        self.final = record
        return record

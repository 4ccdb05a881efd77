"""run.json: what ran, how it ended, with which versions."""

from __future__ import annotations

import json
import platform
import subprocess
from functools import lru_cache
from importlib import metadata
from pathlib import Path

from flexilc.io.atomic import atomic_path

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
    return json.loads((Path(run_dir) / RUN_FILE).read_text())

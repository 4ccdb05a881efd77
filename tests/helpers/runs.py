"""Watching a run folder that a child process is writing."""

import json
import time
from pathlib import Path


def status(run_dir: Path) -> str:
    """The ``status`` of ``run_dir/run.json``, or ``""`` while it is absent or half written."""
    try:
        return json.loads((run_dir / "run.json").read_text())["status"]
    except (FileNotFoundError, json.JSONDecodeError, KeyError):
        return ""


def wait_for(predicate, timeout: float = 120.0, step: float = 0.005) -> bool:
    """Poll ``predicate()`` every ``step`` s until it is true; AssertionError after ``timeout`` s."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if predicate():
            return True
        time.sleep(step)
    raise AssertionError("timed out")

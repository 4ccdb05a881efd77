"""Progress bars that stay quiet when the output is not a terminal."""

from __future__ import annotations

import sys

from hydra.experimental.callback import Callback
from tqdm import tqdm

from flexilc.errors import ConfigError


def check_mode(mode: str) -> None:
    """Refuse an ``output.progress`` that is not ``auto``, ``always`` or ``never`` (ConfigError)."""
    if mode not in ("auto", "always", "never"):
        raise ConfigError(f"output.progress must be auto, always or never, got {mode!r}")


def progress(total: int, desc: str, mode: str = "auto", unit: str = "trial") -> tqdm:
    """A tqdm bar on stderr; ``mode`` is ``auto`` (only on a terminal), ``always`` or ``never``."""
    check_mode(mode)
    disable = mode == "never" or (mode == "auto" and not sys.stderr.isatty())
    return tqdm(total=total, desc=desc, unit=unit, disable=disable, leave=False, file=sys.stderr)


class RunProgress(Callback):
    """Hydra callback: a bar over the jobs of a multirun (``hydra.callbacks.progress``).

    Jobs that run in the launching process (basic launcher) update it; with a launcher whose
    jobs run elsewhere it shows the launch only.
    """

    def __init__(self, total: int, mode: str = "auto"):
        self.total, self.mode, self.bar = total, mode, None

    def on_multirun_start(self, config, **kwargs) -> None:
        self.bar = progress(self.total, "runs", self.mode, unit="run")

    def on_job_end(self, config, job_return, **kwargs) -> None:
        if self.bar is not None:
            self.bar.update()

    def on_multirun_end(self, config, **kwargs) -> None:
        if self.bar is not None:
            self.bar.close()

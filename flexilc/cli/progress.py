"""Progress bars that stay quiet when the output is not a terminal."""

from __future__ import annotations

import sys

from tqdm import tqdm

from flexilc.errors import ConfigError


def progress(total: int, desc: str, mode: str = "auto") -> tqdm:
    """A tqdm bar on stderr; ``mode`` is ``auto`` (only on a terminal), ``always`` or ``never``."""
    if mode not in ("auto", "always", "never"):
        raise ConfigError(f"output.progress must be auto, always or never, got {mode!r}")
    disable = mode == "never" or (mode == "auto" and not sys.stderr.isatty())
    return tqdm(total=total, desc=desc, unit="trial", disable=disable, leave=False, file=sys.stderr)

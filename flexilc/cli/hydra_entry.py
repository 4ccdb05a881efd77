"""Run a task function under real ``@hydra.main`` and turn failures into exit statuses.

Typer hands its leftover arguments here; Hydra sees them as its own command line, so
``-m``, ``--cfg``, ``--info``, ``hydra.run.dir=…``, launchers and sweepers all work.
User mistakes become one line on stderr and exit status 2; a diverged trial, exit 3.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Callable

import hydra
from hydra.errors import HydraException
from omegaconf import DictConfig
from omegaconf.errors import OmegaConfBaseException

from flexilc.config.compose import CONFIG_DIR, CONFIG_NAME
from flexilc.config.schema import register
from flexilc.errors import ConfigError, DivergenceError

EXIT_USAGE = 2
EXIT_DIVERGED = 3


def one_line(exc: BaseException) -> str:
    """An exception message folded to one line, Hydra's search-path listing dropped."""
    text = str(exc)
    cause = exc.__cause__
    if cause is not None and str(cause) and str(cause) not in text:
        text = f"{text}: {cause}"
    text = text.split("Config search path:")[0]
    return " ".join(text.split())


class _DropLine:
    """A stderr wrapper that drops lines starting with ``prefix`` (Hydra's per-job failure
    banner, which repeats what our one-line error says in a single run)."""

    def __init__(self, stream, prefix: str):
        self._stream, self._prefix = stream, prefix

    def write(self, text: str) -> int:
        return len(text) if text.startswith(self._prefix) else self._stream.write(text)

    def __getattr__(self, name):
        return getattr(self._stream, name)


def run_hydra(task: Callable[[DictConfig], object], args: list[str], config_name: str = CONFIG_NAME,
              prog: str = "flexilc") -> None:
    """Call ``task`` through ``@hydra.main`` with ``args`` as Hydra's command line and
    ``config_name`` (a file in conf/) as the primary config."""
    register()
    main = hydra.main(version_base="1.3", config_path=CONFIG_DIR, config_name=config_name)(task)
    argv, stderr, full_error = sys.argv, sys.stderr, os.environ.get("HYDRA_FULL_ERROR")
    sys.argv = [prog, *args]
    if not {"-m", "--multirun"} & set(args):
        sys.stderr = _DropLine(stderr, "Error executing job with overrides")
    os.environ["HYDRA_FULL_ERROR"] = "1"  # let exceptions reach us instead of Hydra's printer
    try:
        main()
    except DivergenceError as exc:
        print(f"flexilc: diverged: {exc}", file=sys.stderr)
        raise SystemExit(EXIT_DIVERGED) from None
    except (ConfigError, HydraException, OmegaConfBaseException) as exc:
        print(f"flexilc: error: {one_line(exc)}", file=sys.stderr)
        raise SystemExit(EXIT_USAGE) from None
    finally:
        sys.argv, sys.stderr = argv, stderr
        if full_error is None:
            os.environ.pop("HYDRA_FULL_ERROR", None)
        else:
            os.environ["HYDRA_FULL_ERROR"] = full_error

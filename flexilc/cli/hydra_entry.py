"""Run a task function under real ``@hydra.main`` and turn failures into exit statuses.

Typer hands its leftover arguments here; Hydra sees them as its own command line, so
``-m``, ``--cfg``, ``--info``, ``hydra.run.dir=…``, launchers and sweepers all work.
User mistakes become one line on stderr and exit status 2; a diverged trial, exit 3.
"""

from __future__ import annotations

import dataclasses
import difflib
import os
import re
import sys
import typing
from collections.abc import Callable

import hydra
from hydra.errors import HydraException
from omegaconf import DictConfig
from omegaconf.errors import OmegaConfBaseException

from flexilc.config.compose import CONFIG_DIR, CONFIG_NAME
from flexilc.config.schema import register
from flexilc.errors import ConfigError, DivergenceError, Interrupted

EXIT_USAGE = 2
EXIT_DIVERGED = 3
EXIT_INTERRUPTED = 130


def one_line(exc: BaseException) -> str:
    """An exception message folded to one line, Hydra's search-path listing dropped, and for a
    misspelt key the closest valid one ("did you mean `learner`?")."""
    text = str(exc)
    cause = exc.__cause__
    if cause is not None and str(cause) and str(cause) not in text:
        text = f"{text}: {cause}"
    text = " ".join(text.split("Config search path:")[0].split())
    match = re.search(r"Could not override '([^']+)'|unknown config key (\S+)|Could not find '([^'/]+)/", text)
    if match:
        key = next(g for g in match.groups() if g)
        close = difflib.get_close_matches(key, known_keys(), n=1, cutoff=0.6)
        if close and close[0] != key:
            text += f" (did you mean `{close[0]}`?)"
    return text


def known_keys() -> list[str]:
    """Every config key of the run schema, dotted (``learner``, ``learner.order``, …)."""
    from flexilc.config.schema import Config

    def walk(schema, prefix):
        hints = typing.get_type_hints(schema)
        for f in dataclasses.fields(schema):
            yield prefix + f.name
            if dataclasses.is_dataclass(hints[f.name]):
                yield from walk(hints[f.name], f"{prefix}{f.name}.")
    return [*walk(Config, ""), "experiment"]


class _DropLine:
    """A stderr wrapper that drops lines starting with ``prefix`` (Hydra's per-job failure
    banner, which repeats what our one-line error, or the sweeper's line per job, says)."""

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
    modes = [a for a in args if a in ("-m", "--multirun", "-c", "--cfg", "-i", "--info", "-r", "--run")]
    if len(modes) > 1:
        raise ConfigError(f"{' and '.join(modes)} do not go together: Hydra takes one of --run, --multirun, --cfg, --info "
                          "(`--cfg job` shows a single run's config)")
    register()
    main = hydra.main(version_base="1.3", config_path=CONFIG_DIR, config_name=config_name)(task)
    argv, stderr, full_error = sys.argv, sys.stderr, os.environ.get("HYDRA_FULL_ERROR")
    sys.argv = [prog, *args]
    sys.stderr = _DropLine(stderr, "Error executing job with overrides")  # our line (or the sweep's) says it
    os.environ["HYDRA_FULL_ERROR"] = "1"  # let exceptions reach us instead of Hydra's printer
    try:
        main()
    except DivergenceError as exc:
        print(f"flexilc: diverged: {exc}", file=sys.stderr)
        raise SystemExit(EXIT_DIVERGED) from None
    except Interrupted as exc:
        print(f"flexilc: interrupted: {exc}", file=sys.stderr)
        raise SystemExit(EXIT_INTERRUPTED) from None
    except (ConfigError, HydraException, OmegaConfBaseException) as exc:
        print(f"flexilc: error: {one_line(exc)}", file=sys.stderr)
        raise SystemExit(EXIT_USAGE) from None
    finally:
        sys.argv, sys.stderr = argv, stderr
        if full_error is None:
            os.environ.pop("HYDRA_FULL_ERROR", None)
        else:
            os.environ["HYDRA_FULL_ERROR"] = full_error

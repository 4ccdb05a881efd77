"""Run a task function under real ``@hydra.main`` and turn failures into exit statuses.

Typer hands its leftover arguments here; Hydra sees them as its own command line, so
``-m``, ``--cfg``, ``--info``, ``hydra.run.dir=…``, launchers and sweepers all work.
User mistakes become one line on stderr and exit status 2; a diverged trial, exit 3.
"""

from __future__ import annotations

import contextlib
import difflib
import io
import os
import re
import shutil
import sys
import textwrap
from collections.abc import Callable

import hydra
from hydra._internal.utils import get_args_parser
from hydra.errors import HydraException
from omegaconf import DictConfig
from omegaconf.errors import OmegaConfBaseException

from flexilc.config.compose import CONFIG_DIR, CONFIG_NAME
from flexilc.config.schema import known_keys, register
from flexilc.errors import ConfigError, DivergenceError, Interrupted

EXIT_USAGE = 2
EXIT_DIVERGED = 3
EXIT_INTERRUPTED = 130


#: Hydra's and OmegaConf's wording -> flexilc's: a key the schema lacks is "unknown", without Hydra's advice
#: to add it with ``+`` (the schema refuses that too: a second failure; the advice stays where it works,
#: adding a key to a dict such as scenario.plant_factors), and OmegaConf's node details go.
_REWORDED = [
    (re.compile(r"Could not override '([^']+)'\.?(?: To append to your config use \+.*?)?:? Key '[^']+' not in '[^']+'"),
     r"unknown config key \1"),
    (re.compile(r" full_key: \S+(?: reference_type=.+?)? object_type=\S+"), ""),
]
_MISSING_OPTION = re.compile(r"Could not find '([^']+)/([^'/]+)' Available options in '[^']+':((?: \S+)*)")


def one_line(exc: BaseException) -> str:
    """An exception message folded to one line, Hydra's search-path listing and advice dropped, and for
    a misspelt key or option the closest valid one ("did you mean `learner`?", "did you mean
    `learner=third_order`?")."""
    text = str(exc)
    cause = exc.__cause__
    if cause is not None and str(cause) and str(cause) not in text:
        text = f"{text}: {cause}"
    text = " ".join(text.split("Config search path:")[0].split())
    for pattern, replacement in _REWORDED:
        text = pattern.sub(replacement, text)
    option = _MISSING_OPTION.search(text)
    if option:
        group, name, options = option.group(1), option.group(2), option.group(3).split()
        close = difflib.get_close_matches(name, options, n=1, cutoff=0.6)
        hint = f"did you mean `{group}={close[0]}`?" if close else f"its options: {', '.join(options)}"
        where = text[:option.start()].removeprefix(f"In '{CONFIG_NAME}': ")
        return f"{where}{group} has no option {name!r} ({hint})"
    match = re.search(r"unknown config key (\S+)|Could not override '([^']+)'", text)
    if match:
        key = next(g for g in match.groups() if g)
        close = difflib.get_close_matches(key, known_keys(), n=1, cutoff=0.6)
        if close and close[0] != key:
            text += f" (did you mean `{close[0]}`?)"
    return text


class _DropLine:
    """A stderr wrapper that drops lines starting with ``prefix`` (Hydra's per-job failure
    banner, which repeats what our one-line error, or the sweeper's line per job, says)."""

    def __init__(self, stream, prefix: str):
        self._stream, self._prefix = stream, prefix

    def write(self, text: str) -> int:
        return len(text) if text.startswith(self._prefix) else self._stream.write(text)

    def __getattr__(self, name):
        return getattr(self._stream, name)


def refuse_unknown_options(args: list[str]) -> None:
    """Refuse an option Hydra does not know (``--trials 10``) with the override it most likely meant
    (``trials=10``), instead of argparse's usage text."""
    _, unknown = get_args_parser().parse_known_args(args)
    option = next((a for a in unknown if a.startswith("-")), None)
    if option is None:
        return
    key, _, value = option.lstrip("-").replace("-", "_").partition("=")
    after = args[args.index(option) + 1:]
    if not value and after and "=" not in after[0] and not after[0].startswith("-"):
        value = after[0]
    close = difflib.get_close_matches(key, known_keys(), n=1, cutoff=0.6)
    if close:
        raise ConfigError(f"{option} is not an option: overrides are key=value, write {close[0]}={value or '…'}")
    raise ConfigError(f"{option} is not an option: overrides are key=value; the options are listed by `flexilc run --help`")


class _Wrapped(io.StringIO):
    """Hydra's help text, its long lines (the list of every experiment preset) wrapped at the terminal's
    width (``COLUMNS``) when it is printed, each continuation indented under the first value."""

    def print_to(self, stream) -> None:
        width = max(40, shutil.get_terminal_size().columns - 1)
        for line in self.getvalue().splitlines():
            lead = re.match(r"\s*(?:[\w./,-]+ ?: )?", line).end()
            stream.write(textwrap.fill(line, width, subsequent_indent=" " * lead, break_on_hyphens=False,
                                       break_long_words=False) + "\n" if len(line) > width else line + "\n")


def run_hydra(task: Callable[[DictConfig], object], args: list[str], config_name: str = CONFIG_NAME,
              prog: str = "flexilc") -> None:
    """Call ``task`` through ``@hydra.main`` with ``args`` as Hydra's command line and
    ``config_name`` (a file in conf/) as the primary config."""
    modes = [a for a in args if a in ("-m", "--multirun", "-c", "--cfg", "-i", "--info", "-r", "--run")]
    if len(modes) > 1:
        raise ConfigError(f"{' and '.join(modes)} do not go together: Hydra takes one of --run, --multirun, --cfg, --info "
                          "(`--cfg job` shows a single run's config)")
    refuse_unknown_options(args)
    if {"-h", "--help", "--hydra-help"} & set(args):
        help_text = _Wrapped()
        try:
            with contextlib.redirect_stdout(help_text):
                _call_hydra(task, args, config_name, prog)
        finally:  # Hydra may end with SystemExit after printing it
            help_text.print_to(sys.stdout)
        return
    _call_hydra(task, args, config_name, prog)


@contextlib.contextmanager
def _mode_from_the_command_line(args: list[str]):
    """Hydra 1.3 composes the whole config once more before the run, only to read ``hydra.mode`` from it
    (``Hydra.get_mode``; 0.2 s of a single run's start-up). No flexilc config sets ``hydra.mode``
    (tests/cli/test_hydra_entry.py checks every file), so unless an override sets it, the mode is
    the command line's: ``-m`` a sweep, else a run, as Hydra decides when ``get_mode`` finds none."""
    from hydra._internal.hydra import Hydra

    if any("hydra.mode" in a.split("=", 1)[0] for a in args):
        yield
        return
    get_mode = Hydra.get_mode
    Hydra.get_mode = lambda self, config_name, overrides: None
    try:
        yield
    finally:
        Hydra.get_mode = get_mode


def _call_hydra(task: Callable[[DictConfig], object], args: list[str], config_name: str, prog: str) -> None:
    """:func:`run_hydra` once its arguments are checked: the call, and the exit status of each failure."""
    register()
    main = hydra.main(version_base="1.3", config_path=CONFIG_DIR, config_name=config_name)(task)
    argv, stderr, full_error = sys.argv, sys.stderr, os.environ.get("HYDRA_FULL_ERROR")
    sys.argv = [prog, *args]
    sys.stderr = _DropLine(stderr, "Error executing job with overrides")  # our line (or the sweep's) says it
    os.environ["HYDRA_FULL_ERROR"] = "1"  # let exceptions reach us instead of Hydra's printer
    try:
        with _mode_from_the_command_line(args):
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

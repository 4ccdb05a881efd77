"""Output sinks: where a run's finished trials go, one trial at a time.

Each entry of ``output.sinks`` (conf/config.yaml) names a class by ``_target_``; a run builds every
enabled one and feeds them alike, so Parquet, Rerun and a format of your own are peers::

    output:
      sinks:
        parquet: {_target_: flexilc.io.parquet.ParquetWriter, histories: ${output.histories}}
        rerun: {_target_: flexilc.io.rerun_log.RecordingWriter, enabled: ${output.rerun}}

A sink is built with the entry's other keys as parameters, plus those of the standard arguments
(:data:`STANDARD`) that its constructor names; ``enabled: false`` leaves it out. Adding a format is
one class with the :class:`Sink` methods and one entry, e.g. ``+output.sinks.csv._target_=my_pkg.CsvSink``.
"""

from __future__ import annotations

import copy
import inspect
import shutil
from pathlib import Path
from typing import Protocol

from omegaconf import DictConfig, OmegaConf

from flexilc.errors import ConfigError
from flexilc.run.history import History
from flexilc.run.memory import GIB

#: The arguments a sink's constructor may name, and what they are: ``out_dir`` (Path, the run
#: directory), ``keys`` (dict, the run keys ``learner``, ``scenario``, ``seed``), ``empty`` (a
#: History with no trial: the grid ``t``, the ``reference``), ``planned`` (int, the trials the run is
#: laid out for) and ``output`` (the ``output`` config node).
STANDARD = ("out_dir", "keys", "empty", "planned", "output")


class Sink(Protocol):
    """What a run's outputs are written through."""

    def add(self, trial: History) -> None:
        """Take one finished trial (a one-trial History; ``trial.first_trial`` is its number)."""

    def close(self) -> tuple[list[str], dict]:
        """Finish the files after the last trial; return their names (in the run directory) and the
        fields this sink adds to run.json (e.g. ``{"rrd_footer": True}``)."""

    def abort(self) -> None:
        """Drop what was written (an error mid-run): no partial file is left behind."""

    # Optional, a static method of the class: ``disk_bytes(trials, samples, joints, **params) -> {file name:
    # bytes}``, about what the sink's files take on disk for ``trials`` trials of ``samples`` samples × ``joints``
    # joints with those of the entry's parameters it names (all with ``**params``), for :func:`disk_need` (a sink
    # without it counts as nothing).


def output_config(config: DictConfig | None, rerun: bool, histories: str) -> DictConfig:
    """The ``output`` node the sinks are built from: the run config's (``conf/config.yaml``'s for an
    Experiment built from Python objects), with ``output.rerun`` = ``rerun`` and ``output.histories`` =
    ``histories`` (:meth:`Experiment.save <flexilc.experiment.experiment.Experiment.save>`'s arguments).

    The config's own node when it already says ``rerun`` and ``histories`` (``flexilc run``), else a copy of
    the whole config with them set, so that entries may interpolate any of it (``${output.histories}``); the
    copy costs about 10 ms, a tenth of a sweep job's own time.
    """
    if config is None:
        from flexilc.config.compose import CONFIG_DIR, CONFIG_NAME

        config = OmegaConf.load(Path(CONFIG_DIR) / f"{CONFIG_NAME}.yaml")
    elif config.output.rerun == rerun and config.output.histories == histories:
        return config.output
    config = copy.deepcopy(config)
    config.output.rerun, config.output.histories = rerun, histories
    return config.output


def _entries(output: DictConfig) -> dict:
    """The enabled entries of ``output.sinks``, each as ``(the class with its own parameters, the standard
    arguments it takes)``, built from nothing: refuses an entry without ``_target_``, a class that cannot
    be imported, lacks a :class:`Sink` method or does not take the entry's parameters."""
    from hydra.errors import InstantiationException
    from hydra.utils import instantiate

    entries = {}
    for name, spec in output.sinks.items():
        if not isinstance(spec, DictConfig) or "_target_" not in spec:
            raise ConfigError(f"output.sinks.{name} must name a class with _target_, got {spec}")
        params = OmegaConf.to_container(spec, resolve=True)
        if not params.pop("enabled", True):
            continue
        try:
            partial = instantiate(params, _partial_=True, _convert_="all")  # imports the class, calls nothing
        except InstantiationException:
            raise ConfigError(f"output.sinks.{name}._target_: cannot import {spec._target_!r}") from None
        missing = [m for m in ("add", "close", "abort") if not callable(getattr(partial.func, m, None))]
        if missing:
            raise ConfigError(f"output.sinks.{name}._target_ {spec._target_} has no {', '.join(missing)} "
                              "(flexilc.experiment.sinks.Sink)")
        signature = inspect.signature(partial.func)
        takes_any = any(p.kind is inspect.Parameter.VAR_KEYWORD for p in signature.parameters.values())
        standard = [k for k in STANDARD if takes_any or k in signature.parameters]
        try:
            signature.bind(**partial.keywords, **dict.fromkeys(standard))
        except TypeError as exc:
            raise ConfigError(f"output.sinks.{name} ({spec._target_}): {exc}") from None
        entries[name] = partial, standard
    return entries


def check_sinks(output: DictConfig) -> dict:
    """Refuse ``output.sinks`` entries that :func:`build_sinks` would refuse, building none; returns the enabled
    entries, what :func:`build_sinks` and :func:`disk_need` take (resolving them costs about 3 ms).

    Raises
    ------
    ConfigError
        For an entry that cannot be built: no ``_target_``, no such class, a parameter it does not take.
    """
    return _entries(output)


def build_sinks(output: DictConfig, entries: dict, out_dir: Path, keys: dict, empty: History,
                planned: int) -> list[Sink]:
    """Every sink of ``entries`` (:func:`check_sinks` of ``output``), in its order, for a run in ``out_dir``
    (see :data:`STANDARD`)."""
    given = {"out_dir": Path(out_dir), "keys": keys, "empty": empty, "planned": planned, "output": output}
    sinks: list[Sink] = []
    try:
        for partial, standard in entries.values():
            sinks.append(partial(**{k: given[k] for k in standard}))
    except BaseException:
        for sink in sinks:
            sink.abort()
        raise
    return sinks


def disk_need(entries: dict, trials: int, samples: int, joints: int) -> dict[str, float]:
    """{file name: bytes}, about what the sinks of ``entries`` (:func:`check_sinks`) write for ``trials`` trials of
    ``samples`` samples × ``joints`` joints: each class's static ``disk_bytes`` with its entry's parameters (see
    :class:`Sink`), computed from the config alone, before any sink is built."""
    sizes: dict[str, float] = {}
    for partial, _ in entries.values():
        estimate = getattr(partial.func, "disk_bytes", None)
        if estimate is not None:  # given the entry's parameters it names (all of them if it takes **params)
            named = inspect.signature(estimate).parameters
            takes_any = any(p.kind is inspect.Parameter.VAR_KEYWORD for p in named.values())
            sizes.update(estimate(trials, samples, joints,
                                  **{k: v for k, v in partial.keywords.items() if takes_any or k in named}))
    return sizes


def check_disk(sizes: dict[str, float], out_dir: Path, what: str) -> None:
    """Refuse, before the first trial, outputs of ``sizes`` ({file name: bytes}, :func:`disk_need`; summed over the
    jobs of a sweep) that would not fit the free space of the file system of ``out_dir`` (or of its nearest existing
    parent), ``shutil.disk_usage``'s; ``what`` says whose outputs they are ("30 trials", "the 128 jobs"). A run of a
    million samples a trial otherwise simulated for minutes and then stopped on a full disk.

    Raises
    ------
    ConfigError
        One line with the files, the need, the free space and what to change.
    """
    existing = Path(out_dir).absolute()
    while not existing.exists() and existing != existing.parent:
        existing = existing.parent
    need, free = sum(sizes.values()), shutil.disk_usage(existing).free
    if need > free:
        files = ", ".join(f"{name} {size / GIB:.3g} GiB" for name, size in sizes.items() if size)
        raise ConfigError(f"the outputs of {what} would need about {need / GIB:.3g} GiB in {out_dir} "
                          f"({files}), {free / GIB:.3g} GiB free; leave run.rrd out (output.rerun=false), keep fewer "
                          "histories (output.histories=last or summary), raise sim.dt or shorten sim.T")


def check_sweep_disk(per_job: list[dict[str, float]], sweep_dir: str) -> None:
    """:func:`check_disk` of a sweep's jobs together: ``per_job``, each job's {file name: bytes}, summed per file
    name against the free space of ``sweep_dir``'s file system (each job's own check sees only its files)."""
    total: dict[str, float] = {}
    for sizes in per_job:
        for name, size in sizes.items():
            total[name] = total.get(name, 0.0) + size
    check_disk(total, Path(sweep_dir), f"the {len(per_job)} jobs")

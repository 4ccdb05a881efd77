"""``hydra/sweeper=flexilc``: Hydra's basic sweeper, with a check of the jobs sized for big sweeps.

Hydra's basic sweeper composes every job's config in the launching process before it launches
any (``validate_batch_is_legal``), then the launcher composes each again where the job runs. At
about 80 ms a composition that is 10 s of serial work for 128 jobs, before the first job starts,
whatever the launcher. This sweeper composes one job per distinct set of config-group choices
(``learner=…``, ``scenario=…``, additions and deletions) and applies each job's plain value
overrides (``seed=3``, ``learner.B=[0.4]``) to a copy of it, which checks their keys and types
against the schema as composition does; then it runs flexilc's own checks of every value on the
job's config (:func:`flexilc.cli.run_job.check_job`: the checks of a run's build and outputs, a
plant built once per distinct plant config, no gravity feed-forward). A sweep with a bad key, group option or
value in any job (``trials=5,0``) fails before any job runs, with one line naming the job, and so does a sweep
whose jobs' files together would not fit the free space of the sweep directory
(:func:`flexilc.experiment.sinks.check_sweep_disk`); with
``max_batch_size`` set, every batch is checked before the first is launched. Launching is
Hydra's launcher's, unchanged; a launcher with a ``check_jobs`` method (``hydra/launcher=flexilc``) makes
the check itself, on the processes that run the jobs, and is closed when the sweep ends.

At the end it prints one line on how the jobs ended (``flexilc collect`` gives the detail).
Its config node is conf/hydra/sweeper/flexilc.yaml.
"""

from __future__ import annotations

import copy
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from hydra._internal.core_plugins.basic_sweeper import BasicSweeper
from hydra.core.override_parser.overrides_parser import OverridesParser
from hydra.core.override_parser.types import Override, OverrideType
from hydra.errors import ConfigCompositionException
from omegaconf import OmegaConf, open_dict
from omegaconf.errors import ConfigAttributeError, ConfigKeyError, OmegaConfBaseException


class FlexilcSweeper(BasicSweeper):
    """Hydra's :class:`BasicSweeper` with :meth:`validate_batch_is_legal` composing one job per
    distinct set of config-group choices and checking every job's values, and a one-line account
    of the jobs at the end."""

    def validate_batch_is_legal(self, batch: Sequence[Sequence[str]]) -> None:
        """Check every job of the sweep (all batches, with the first) as :func:`flexilc.config.build.build_run`
        would, before any job starts; raise a one-line error naming the first bad job. A launcher that
        checks jobs itself (``check_jobs``: hydra/launcher=flexilc, on its workers) is handed them."""
        if self.overrides is not None and self.batch_index > 1:
            return  # checked with the first batch
        jobs = [job for b in self.overrides for job in b] if self.overrides is not None else list(batch)
        if hasattr(self.launcher, "check_jobs"):
            self.launcher.check_jobs(jobs)
            return
        from flexilc.cli.run_job import check_job  # the numeric core, imported only when a sweep is checked
        from flexilc.errors import ConfigError
        from flexilc.experiment.sinks import check_sweep_disk

        composer = JobComposer(self.hydra_context.config_loader, self.config)
        cache: dict = {}  # what check_job computes once per sweep (plants, RK4 step limits)
        sizes = []
        for num, overrides in enumerate(jobs):
            cfg = composer.job(overrides)
            try:
                sizes.append(check_job(cfg, cache))
            except ConfigError as exc:
                raise ConfigError(f"job {num} ({' '.join(overrides)}): {exc}") from None
        check_sweep_disk(sizes, str(self.config.hydra.sweep.dir))

    def sweep(self, arguments: list[str]) -> Any:
        try:
            return super().sweep(arguments)
        finally:
            if hasattr(self.launcher, "close"):  # a launcher that keeps workers from its check_jobs
                self.launcher.close()
            if self.overrides is not None:  # the jobs were laid out: say how they ended
                from flexilc.apps.collect import sweep_report
                for line in sweep_report(Path(self.config.hydra.sweep.dir)):
                    print(line, file=sys.stderr)


class JobComposer:
    """Each job's config from its overrides, composed once per distinct set of config-group choices.

    A job's overrides split into choices (group options, additions, deletions, ``hydra.*`` keys: what
    composition needs) and plain values (``seed=3``, ``learner.B=[0.4]``); the choices are composed with
    the sweep's master config once (``loader.load_sweep_config``), the values applied to that config in
    place (:class:`JobConfigs`).
    """

    def __init__(self, loader, master):
        self.loader, self.master = loader, master
        self.parser = OverridesParser.create(config_loader=loader)
        self._groups: dict[str, bool] = {}
        self._parsed: dict[str, Override] = {}  # a sweep's jobs repeat a few override strings
        self._composed: dict[tuple, JobConfigs] = {}

    def plain_value(self, o: Override) -> bool:
        """Whether ``o`` sets a value (no group option, addition, deletion or ``hydra.*`` key)."""
        if o.type != OverrideType.CHANGE or o.package is not None or o.key_or_group.startswith("hydra."):
            return False
        if o.key_or_group not in self._groups:
            self._groups[o.key_or_group] = bool(self.loader.get_group_options(o.key_or_group))
        return not self._groups[o.key_or_group]

    def split(self, overrides: Sequence[str]) -> tuple[list[Override], tuple[str, ...], list[Override]]:
        """A job's parsed ``overrides``, its choices (as written) and its plain values."""
        for line in overrides:
            if line not in self._parsed:
                self._parsed[line] = self.parser.parse_overrides([line])[0]
        parsed = [self._parsed[line] for line in overrides]
        return (parsed, tuple(o.input_line for o in parsed if not self.plain_value(o)),
                [o for o in parsed if self.plain_value(o)])

    def compose(self, choices: tuple[str, ...]):
        """The job config (``hydra`` node included) of ``choices``, composed anew."""
        return self.loader.load_sweep_config(master_config=self.master, sweep_overrides=list(choices))

    def job(self, overrides: Sequence[str]):
        """The task's config (no ``hydra`` node) of the job with ``overrides``, changed in place by the next call."""
        _, choices, values = self.split(overrides)
        if choices not in self._composed:
            cfg = self.compose(choices)
            with open_dict(cfg):
                del cfg["hydra"]  # a job's config, as the task function gets it
            self._composed[choices] = JobConfigs(cfg)
        return self._composed[choices].job(values)


class JobConfigs:
    """The config composed for one set of group choices, turned into each job's config in place: the keys
    the previous job changed go back to their composed values, then the job's values are applied (a copy
    of the whole config per job took longer than the checks). A run config holds no interpolation
    outside its ``hydra`` node, so the composed values are kept as they read."""

    def __init__(self, cfg):
        self.cfg, self._composed, self._changed = cfg, {}, []

    def job(self, values: list[Override]):
        """The config of the job whose plain value overrides are ``values``."""
        for key in self._changed:
            OmegaConf.update(self.cfg, key, self._composed[key], merge=False)
        self._changed = []
        for o in values:
            if o.key_or_group not in self._composed:
                self._composed[o.key_or_group] = copy.deepcopy(OmegaConf.select(self.cfg, o.key_or_group))
            self._changed.append(o.key_or_group)
            _apply(self.cfg, o)
        return self.cfg


def _apply(cfg, o: Override) -> None:
    """Apply one plain value override as Hydra's composition does, failing with Hydra's message (a key
    the schema lacks, a value of the wrong type)."""
    try:
        OmegaConf.update(cfg, o.key_or_group, o.value(), merge=True)
    except (ConfigAttributeError, ConfigKeyError) as exc:
        raise ConfigCompositionException(f"Could not override '{o.key_or_group}'.\n"
                                         f"To append to your config use +{o.input_line}") from exc
    except OmegaConfBaseException as exc:
        raise ConfigCompositionException(f"Error merging override {o.input_line}") from exc

"""``hydra/sweeper=flexilc``: Hydra's basic sweeper, with a check of the jobs sized for big sweeps.

Hydra's basic sweeper composes every job's config in the launching process before it launches
any (``validate_batch_is_legal``), then the launcher composes each again where the job runs. At
about 80 ms a composition that is 10 s of serial work for 128 jobs, before the first job starts,
whatever the launcher. This sweeper composes one job per distinct set of config-group choices
(``learner=…``, ``scenario=…``, additions and deletions) and applies each distinct plain value
override (``seed=3``, ``learner.B=[0.4]``) to that composed config, which checks its key and type
against the schema as composition does. A sweep with a bad key, group option or value still
fails before any job runs, with Hydra's message. Launching is Hydra's launcher's, unchanged.

At the end it prints one line on how the jobs ended (``flexilc collect`` gives the detail).
Its config node is conf/hydra/sweeper/flexilc.yaml.
"""

from __future__ import annotations

import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from hydra._internal.core_plugins.basic_sweeper import BasicSweeper
from hydra.core.override_parser.overrides_parser import OverridesParser
from hydra.core.override_parser.types import Override, OverrideType
from hydra.errors import ConfigCompositionException
from omegaconf import OmegaConf
from omegaconf.errors import ConfigAttributeError, ConfigKeyError, OmegaConfBaseException


class FlexilcSweeper(BasicSweeper):
    """Hydra's :class:`BasicSweeper` with :meth:`validate_batch_is_legal` composing one job per
    distinct set of config-group choices, and a one-line account of the jobs at the end."""

    def validate_batch_is_legal(self, batch: Sequence[Sequence[str]]) -> None:
        loader = self.hydra_context.config_loader
        parser = OverridesParser.create(config_loader=loader)
        groups: dict[str, bool] = {}

        def plain_value(o: Override) -> bool:
            if o.type != OverrideType.CHANGE or o.package is not None or o.key_or_group.startswith("hydra."):
                return False
            if o.key_or_group not in groups:
                groups[o.key_or_group] = bool(loader.get_group_options(o.key_or_group))
            return not groups[o.key_or_group]

        composed: dict[tuple, Any] = {}
        checked: set[tuple] = set()
        for overrides in batch:
            parsed = parser.parse_overrides(list(overrides))
            choices = tuple(o.input_line for o in parsed if not plain_value(o))
            values = [o for o in parsed if plain_value(o)]
            if choices not in composed:
                composed[choices] = loader.load_sweep_config(master_config=self.config, sweep_overrides=list(overrides))
                checked.update((choices, o.input_line) for o in values)
                continue
            for o in values:
                if (choices, o.input_line) in checked:
                    continue
                checked.add((choices, o.input_line))
                try:
                    OmegaConf.update(composed[choices], o.key_or_group, o.value(), merge=True)
                except (ConfigAttributeError, ConfigKeyError) as exc:
                    raise ConfigCompositionException(
                        f"Could not override '{o.key_or_group}'.\nTo append to your config use +{o.input_line}") from exc
                except OmegaConfBaseException as exc:
                    raise ConfigCompositionException(f"Error merging override {o.input_line}") from exc

    def sweep(self, arguments: list[str]) -> Any:
        try:
            return super().sweep(arguments)
        finally:
            if self.overrides is not None:  # the jobs were laid out: say how they ended
                from flexilc.sweep.collect import sweep_report
                for line in sweep_report(Path(self.config.hydra.sweep.dir)):
                    print(line, file=sys.stderr)

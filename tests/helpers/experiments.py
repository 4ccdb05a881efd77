"""Experiments built through the real config files."""

from flexilc.experiment.experiment import Experiment


def setup_for(*overrides: str) -> Experiment:
    """The :class:`~flexilc.experiment.experiment.Experiment` of ``flexilc run overrides...`` (conf/ and experiments/)."""
    return Experiment.from_overrides(*overrides)

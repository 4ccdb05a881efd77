"""One run and its record: the :class:`Experiment` that holds a run's parts (built from config by
:mod:`flexilc.config`), run.json (:mod:`.record`), the output sinks a run streams its trials to
(:mod:`.sinks`) and saved runs read back (:mod:`.saved`)."""

__all__ = ["Experiment"]


def __getattr__(name: str):
    """``flexilc.experiment.Experiment``, imported on first use: reading a run's record loads no numerics."""
    if name == "Experiment":
        from flexilc.experiment.experiment import Experiment

        return Experiment
    raise AttributeError(f"module 'flexilc.experiment' has no attribute {name!r}")

"""flexilc: iterative learning control experiments on elastic-joint robot arms.

The core (plant, reference, feedback, learners, scenario, driver) is pure: it takes
arrays and small objects and returns histories. Parquet, Rerun, figures and the
command line live at the edges (:mod:`flexilc.io`, :mod:`flexilc.cli`) and only
consume those histories.
"""

__version__ = "0.1.0"
__all__ = ["Batch", "Experiment"]


def __getattr__(name: str):
    """``flexilc.Experiment`` and ``flexilc.Batch``, imported on first use so that ``import flexilc`` stays cheap."""
    if name == "Experiment":
        from flexilc.experiment.experiment import Experiment

        return Experiment
    if name == "Batch":
        from flexilc.experiment.batch import Batch

        return Batch
    raise AttributeError(f"module 'flexilc' has no attribute {name!r}")

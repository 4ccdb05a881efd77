"""Learning laws. A learner maps past inputs and past measured errors to the next input
and never calls the simulator, so the same object can drive a real arm (:class:`Learner`)."""

from flexilc.learners.base import Learner
from flexilc.learners.higher_order import ErrorSignal, HigherOrderILC
from flexilc.learners.model_based import GradientILC, ModelBasedILC, NormOptimalILC
from flexilc.learners.q_filter import ZeroPhaseLowPass

__all__ = ["ErrorSignal", "GradientILC", "HigherOrderILC", "Learner", "ModelBasedILC", "NormOptimalILC",
           "ZeroPhaseLowPass"]

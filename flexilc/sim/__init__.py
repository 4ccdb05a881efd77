"""Simulation: the time grid, the compiled RK4 kernel and one-trial simulation."""

from flexilc.sim.grid import TimeGrid
from flexilc.sim.trial import ClosedLoop, TrialResult

__all__ = ["TimeGrid", "ClosedLoop", "TrialResult"]

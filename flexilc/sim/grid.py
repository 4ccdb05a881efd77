"""The sampling grid of one trial: t_j = j·dt, j = 0 … N−1."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from flexilc.errors import ConfigError


@dataclass(frozen=True)
class TimeGrid:
    """Fixed-step time grid.

    Parameters
    ----------
    dt : float
        Integration and sampling step, s (0 < dt < T).
    T : float
        Trial horizon, s. The grid has N = round(T/dt) + 1 samples.
    """

    dt: float = 1e-3
    T: float = 3.0

    def __post_init__(self):
        if not (np.isfinite(self.dt) and self.dt > 0):
            raise ConfigError(f"sim.dt must be a positive number of seconds, got {self.dt}")
        if not (np.isfinite(self.T) and self.T > 0):
            raise ConfigError(f"sim.T must be a positive number of seconds, got {self.T}")
        if self.dt >= self.T:
            raise ConfigError(f"sim.dt must be smaller than sim.T, got dt = {self.dt} ≥ T = {self.T}")
        steps = self.T / self.dt
        if abs(steps - round(steps)) > 1e-6 * steps:
            raise ConfigError(f"sim.T must be a whole number of steps dt, got T/dt = {steps:.6g}")

    @property
    def n_samples(self) -> int:
        """N, the number of samples including t = 0 and t = T."""
        return int(round(self.T / self.dt)) + 1

    @property
    def t(self) -> np.ndarray:
        """Sample times t_j = j·dt, s, shape (N,)."""
        return np.arange(self.n_samples) * self.dt

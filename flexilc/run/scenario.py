"""Scenarios of the paper's section 6: how the true trial differs from the nominal one."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from flexilc.errors import ConfigError


@dataclass(frozen=True)
class Scenario:
    """Initial-state error, plant mismatch and measurement noise of every trial.

    Parameters
    ----------
    name : str
        Scenario name, stored with the results.
    delta : tuple of float
        Initial link-angle error δ, rad, shape (n,), or empty for none: q(0) = q_d(0) + δ in every trial.
    plant_factors : dict of str to float
        Factors applied to nominal plant parameters to make the true plant,
        e.g. ``{"m2": 1.2}`` (section 6.3). The learner keeps its nominal gains.
    noise_std : tuple of 3 float
        Standard deviations of white Gaussian noise on the measured q (rad), dq (rad/s)
        and ddq (rad/s²) that the learner sees (section 4, remark 2b). The stored errors
        are the true ones, before noise.
    """

    name: str = "nominal"
    delta: tuple = ()
    plant_factors: dict = field(default_factory=dict)
    noise_std: tuple = (0.0, 0.0, 0.0)

    def __post_init__(self):
        object.__setattr__(self, "delta", tuple(float(d) for d in self.delta))
        object.__setattr__(self, "noise_std", tuple(float(s) for s in self.noise_std))
        object.__setattr__(self, "plant_factors", {str(k): float(v) for k, v in dict(self.plant_factors).items()})
        if not np.all(np.isfinite(self.delta)):
            raise ConfigError(f"scenario.delta must be finite, got {list(self.delta)}")
        for key, s in zip(("q", "dq", "ddq"), self.noise_std, strict=True):
            if not (np.isfinite(s) and s >= 0):
                raise ConfigError(f"scenario.noise.{key} must be a standard deviation ≥ 0, got {s}")
        for key, f in self.plant_factors.items():
            if not (np.isfinite(f) and f > 0):
                raise ConfigError(f"scenario.plant_factors.{key} must be a positive factor, got {f}")

    @property
    def noisy(self) -> bool:
        return any(s > 0 for s in self.noise_std)

    def measure(self, errors: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """Errors as the learner sees them: e = y_d − (y + n), input and output shape (3, N, n)."""
        if not self.noisy:
            return errors
        noise = rng.standard_normal(errors.shape)
        noise *= np.asarray(self.noise_std)[:, None, None]
        return np.subtract(errors, noise, out=noise)

"""Zero-phase low-pass Q-filter for the learning update.

A Butterworth filter applied forward and backward (``scipy.signal.filtfilt``): no phase
lag, magnitude |Q(e^{jω})|², which is what a convergence check must use.

The edges use Gustafsson's initial conditions (``method="gust"``). filtfilt's default odd
padding of a few samples is far too short for a cutoff this low relative to the sample rate:
on 3001 samples at 0.4 Hz / 1 kHz it gives the lifted filter matrix a 2-norm of 16 (the
edges amplify), against 1.01 with Gustafsson's method.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy import signal

from flexilc.errors import ConfigError


@dataclass(frozen=True)
class ZeroPhaseLowPass:
    """Forward–backward Butterworth low-pass.

    Parameters
    ----------
    cutoff_hz : float
        −3 dB frequency of one pass, Hz (0 < cutoff < Nyquist).
    order : int
        Butterworth order of one pass (≥ 1).
    dt : float
        Sample time, s.
    key : str
        The config key it comes from, for error messages.
    """

    cutoff_hz: float
    order: int
    dt: float
    key: str = "learner.q_filter"
    _ba: tuple = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        nyquist = 0.5 / self.dt
        if not 0 < self.cutoff_hz < nyquist:
            raise ConfigError(f"{self.key}.cutoff_hz must be in (0, {nyquist:g}) Hz, got {self.cutoff_hz}")
        if self.order < 1:
            raise ConfigError(f"{self.key}.order must be ≥ 1, got {self.order}")
        b, a = signal.butter(self.order, self.cutoff_hz / nyquist)
        pole = float(np.abs(np.roots(a)).max())
        if not pole < 1.0 - 1e-9:  # Gustafsson's edges need the (b, a) form, which degrades at high order
            raise ConfigError(f"{self.key}: order {self.order} at {self.cutoff_hz:g} Hz is numerically unstable "
                              f"in transfer-function form (largest pole modulus {pole:.6f}); lower the order or raise "
                              "the cutoff")
        object.__setattr__(self, "_ba", (b, a))

    def __call__(self, x: np.ndarray) -> np.ndarray:
        """Filter along time (axis 0); ``x`` has shape (N, ...)."""
        b, a = self._ba
        return signal.filtfilt(b, a, x, axis=0, method="gust")

    def gain(self, omega: np.ndarray) -> np.ndarray:
        """|Q(e^{jωdt})| of the whole zero-phase filter, i.e. the one-pass magnitude squared.

        ``omega`` in rad/s.
        """
        b, a = self._ba
        _, h = signal.freqz(b, a, worN=np.asarray(omega) * self.dt)
        return np.abs(h) ** 2

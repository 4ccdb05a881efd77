"""Zero-phase low-pass Q-filter for the learning update.

A Butterworth filter in second-order sections applied forward and backward
(``scipy.signal.sosfiltfilt``): no phase lag, magnitude |Q(e^{jω})|², which is what a
convergence check must use. Second-order sections keep every order the schema accepts
(1 … :data:`MAX_ORDER`) numerically stable; the transfer-function (b, a) form of a 6th-order
filter at 0.4 Hz / 1 kHz already has a pole outside the unit circle (modulus 1.0017).

The edges: the signal is extended by its mirror image (``padtype="even"``) over N − 1 samples,
the longest extension there is. Short odd padding (filtfilt's default of a few samples) makes the
edges amplify: on 3001 samples the lifted filter matrix has a 2-norm of 4.87 at 4 Hz and 16.1 at
0.4 Hz. The long even extension gives 1.0003 and 1.0001 (Gustafsson's initial conditions, which
need the (b, a) form, gave 1.0039 and 1.0105).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy import signal

from flexilc.errors import ConfigError

#: Highest Butterworth order of one pass.
MAX_ORDER = 12


@dataclass(frozen=True)
class ZeroPhaseLowPass:
    """Forward–backward Butterworth low-pass.

    Parameters
    ----------
    cutoff_hz : float
        −3 dB frequency of one pass, Hz (0 < cutoff < Nyquist).
    order : int
        Butterworth order of one pass (1 … :data:`MAX_ORDER`).
    dt : float
        Sample time, s.
    key : str
        The config key it comes from, for error messages.
    """

    cutoff_hz: float
    order: int
    dt: float
    key: str = "learner.q_filter"
    _sos: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        nyquist = 0.5 / self.dt
        if not 0 < self.cutoff_hz < nyquist:
            raise ConfigError(f"{self.key}.cutoff_hz must be in (0, {nyquist:g}) Hz, got {self.cutoff_hz}")
        if not 1 <= self.order <= MAX_ORDER:
            raise ConfigError(f"{self.key}.order must be in 1 … {MAX_ORDER}, got {self.order}")
        sos = signal.butter(self.order, self.cutoff_hz / nyquist, output="sos")
        object.__setattr__(self, "_sos", sos)

    @property
    def poles(self) -> np.ndarray:
        """Poles of one pass in the z-plane (all inside the unit circle), section by section."""
        return np.concatenate([np.roots(section[3:]) for section in self._sos])

    def __call__(self, x: np.ndarray) -> np.ndarray:
        """Filter along time (axis 0); ``x`` has shape (N, ...) with N ≥ 2."""
        x = np.asarray(x, dtype=float)
        return signal.sosfiltfilt(self._sos, x, axis=0, padtype="even", padlen=x.shape[0] - 1)

    def gain(self, omega: np.ndarray) -> np.ndarray:
        """|Q(e^{jωdt})| of the whole zero-phase filter, i.e. the one-pass magnitude squared.

        ``omega`` in rad/s.
        """
        _, h = signal.sosfreqz(self._sos, worN=np.asarray(omega) * self.dt)
        return np.abs(h) ** 2

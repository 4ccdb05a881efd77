"""What a run of trials returns: the histories every output is made from."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

SIGNALS = ("e_q", "e_dq", "e_ddq")


@dataclass
class History:
    """Trial-by-trial histories of one run.

    Attributes
    ----------
    t : ndarray, shape (N,)
        Sample times, s.
    x : ndarray, shape (K, N, 4n)
        State (q, dq, th, dth) of each finished trial, rad and rad/s.
    ddq : ndarray, shape (K, N, n)
        Link accelerations, rad/s².
    u : ndarray, shape (K, N, n)
        Motor torques, N·m.
    v : ndarray, shape (K, N, n)
        Learning inputs, N·m.
    errors : ndarray, shape (K, 3, N, n)
        True (e_q, e_dq, e_ddq) = desired minus true signal, before measurement noise.
    reference : ndarray, shape (3, N, n)
        q_d (rad), dq_d (rad/s), ddq_d (rad/s²) at the samples.
    status : str
        ``complete`` or ``diverged``.
    diverged_trial : int or None
        1-based trial that diverged (not among the K kept).
    diverged_t : float or None
        Time of its first inadmissible sample, s.
    diverged_reason : str or None
    keys : dict
        Run keys (``learner``, ``scenario``, ``seed``) the outputs are labelled with.
    """

    t: np.ndarray
    x: np.ndarray
    ddq: np.ndarray
    u: np.ndarray
    v: np.ndarray
    errors: np.ndarray
    reference: np.ndarray
    status: str = "complete"
    diverged_trial: int | None = None
    diverged_t: float | None = None
    diverged_reason: str | None = None
    keys: dict = field(default_factory=lambda: {"learner": "learner", "scenario": "nominal", "seed": 0})

    @property
    def n_trials(self) -> int:
        """K, the number of finished trials."""
        return self.x.shape[0]

    @property
    def n_joints(self) -> int:
        return self.v.shape[2]

    def max_abs(self, signal: str = "e_q") -> np.ndarray:
        """max_t |signal| per trial and joint, shape (K, n)."""
        return np.abs(self.errors[:, SIGNALS.index(signal)]).max(axis=1)

    def rms(self, signal: str = "e_q") -> np.ndarray:
        """RMS over the trial per trial and joint, shape (K, n)."""
        return np.sqrt(np.mean(self.errors[:, SIGNALS.index(signal)] ** 2, axis=1))

    def frame(self):
        """The long error table as a pandas DataFrame, equal to what ``errors.parquet`` holds."""
        from flexilc.io.parquet import errors_table

        return errors_table(self, self.keys).to_pandas()

"""What a run of trials returns: the histories every output is made from."""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from flexilc.run.outcome import Outcome

SIGNALS = ("e_q", "e_dq", "e_ddq")
#: A commanded torque is saturated when |u| > u_max + this, N·m: the drive's clip changes it by more than a
#: micro-N·m (an update that puts u on the limit lands within its solver's tolerance of it, not beyond).
SATURATION_TOL = 1e-6
#: The per-trial arrays of a :class:`History`, trial first.
TRIAL_ARRAYS = ("x", "ddq", "u", "v", "errors")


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
        Commanded motor torques (before the drives' clip), N·m.
    v : ndarray, shape (K, N, n)
        Learning inputs, N·m.
    errors : ndarray, shape (K, 3, N, n)
        True (e_q, e_dq, e_ddq) = desired minus true signal, before measurement noise.
    reference : ndarray, shape (3, N, n)
        q_d (rad), dq_d (rad/s), ddq_d (rad/s²) at the samples.
    outcome : Outcome
        How the run ended (``complete``, ``diverged`` with the trial that diverged, not among the K
        kept, or ``interrupted`` after K trials); :attr:`status` and the ``diverged_*`` properties read it.
    keys : dict
        Run keys (``learner``, ``scenario``, ``seed``) the outputs are labelled with.
    first_trial : int
        Number of the first kept trial (1 for a whole run; k for the one-trial histories that
        :func:`flexilc.run.driver.iterate_trials` yields).
    u_max : ndarray, shape (n,), optional
        The drives' torque limits, N·m (``inf`` where none; None: no limit), which :attr:`sat_frac` counts
        against (:attr:`flexilc.sim.trial.ClosedLoop.u_max`; the Experiment sets it, as it sets ``keys``).
    """

    t: np.ndarray
    x: np.ndarray
    ddq: np.ndarray
    u: np.ndarray
    v: np.ndarray
    errors: np.ndarray
    reference: np.ndarray
    outcome: Outcome = field(default_factory=Outcome)
    keys: dict = field(default_factory=lambda: {"learner": "learner", "scenario": "nominal", "seed": 0})
    first_trial: int = 1
    u_max: np.ndarray | None = None

    @property
    def status(self) -> str:
        """``complete``, ``diverged`` or ``interrupted`` (:class:`~flexilc.run.outcome.Outcome`)."""
        return self.outcome.status

    @property
    def diverged_trial(self) -> int | None:
        """1-based trial that diverged (not among the kept ones), or None."""
        return self.outcome.diverged_trial

    @property
    def diverged_t(self) -> float | None:
        """Time of the diverged trial's first inadmissible sample, s, or None."""
        return self.outcome.diverged_t

    @property
    def diverged_reason(self) -> str | None:
        """What the diverged trial did (a non-finite state, an angle beyond the bound, the learner's error), or None."""
        return self.outcome.diverged_reason

    @property
    def n_trials(self) -> int:
        """K, the number of finished trials."""
        return self.x.shape[0]

    @property
    def n_joints(self) -> int:
        return self.v.shape[2]

    @classmethod
    def blank(cls, t: np.ndarray, reference: np.ndarray, trials: int, outcome: Outcome | None = None,
              keys: dict | None = None, u_max: np.ndarray | None = None) -> History:
        """A history with room for ``trials`` trials on the grid ``t`` (N,) for the reference (3, N, n), its
        arrays allocated but not filled (a driver writes each trial into its slot), ending as ``outcome``."""
        N, n = reference.shape[1], reference.shape[2]
        return cls(t=t, x=np.empty((trials, N, 4 * n)), ddq=np.empty((trials, N, n)), u=np.empty((trials, N, n)),
                   v=np.empty((trials, N, n)), errors=np.empty((trials, 3, N, n)), reference=reference,
                   outcome=outcome or Outcome(), keys=dict(keys or {"learner": "learner", "scenario": "nominal", "seed": 0}),
                   u_max=u_max)

    @classmethod
    def empty(cls, t: np.ndarray, reference: np.ndarray, keys: dict | None = None,
              outcome: Outcome | None = None, u_max: np.ndarray | None = None) -> History:
        """A history with no trial on the grid ``t`` (N,) for the reference (3, N, n), ending as ``outcome``."""
        return cls.blank(t, reference, 0, outcome, keys, u_max)

    @property
    def trial_numbers(self) -> np.ndarray:
        """1-based numbers of the kept trials, shape (K,)."""
        return np.arange(self.first_trial, self.first_trial + self.n_trials)

    def trials(self):
        """The kept trials one at a time, each as a one-trial History (for the streaming writers)."""
        for i in range(self.n_trials):
            yield History(t=self.t, x=self.x[i:i + 1], ddq=self.ddq[i:i + 1], u=self.u[i:i + 1], v=self.v[i:i + 1],
                          errors=self.errors[i:i + 1], reference=self.reference, keys=self.keys,
                          first_trial=self.first_trial + i, u_max=self.u_max)

    @cached_property
    def _error_pass(self) -> tuple[np.ndarray, np.ndarray]:
        """max_t |e| and Σ_t e² per trial, error signal and joint, each (K, 3, n), from one compiled pass."""
        from flexilc.run.sample_stats import over_samples  # numba, loaded when a trial's figures are first asked for

        K, _, N, n = self.errors.shape
        peak, squares, _ = over_samples(np.ascontiguousarray(self.errors).reshape(3 * K, N, n), np.full(n, np.inf))
        return peak.reshape(K, 3, n), squares.reshape(K, 3, n)

    @cached_property
    def _torque_pass(self) -> tuple[np.ndarray, np.ndarray]:
        """Peak commanded |u| and the number of samples beyond u_max (+ :data:`SATURATION_TOL`), each (K, n)."""
        from flexilc.run.sample_stats import over_samples

        peak, _, beyond = over_samples(np.ascontiguousarray(self.u), self.limits + SATURATION_TOL)
        return peak, beyond

    @cached_property
    def max_abs_all(self) -> np.ndarray:
        """max_t |e| per trial, error signal (:data:`SIGNALS`) and joint, shape (K, 3, n); computed once,
        so every output of a trial (summary.parquet, run.rrd, run.json) shares it."""
        return self._error_pass[0]

    @cached_property
    def rms_all(self) -> np.ndarray:
        """RMS over the trial per trial, error signal and joint, shape (K, 3, n); computed once.

        The sum over the samples is NumPy's ``np.mean(errors ** 2, axis=2)`` to the last bit: NumPy adds an
        axis that is not the innermost one sample after sample, as :func:`~flexilc.run.sample_stats.over_samples`
        does; with one joint the samples are the innermost axis, which NumPy sums pairwise, so that case is left
        to NumPy."""
        if self.n_joints < 2 or not self.errors.flags.c_contiguous:
            return np.sqrt(np.mean(self.errors ** 2, axis=2))
        return np.sqrt(self._error_pass[1] / self.errors.shape[2])

    @property
    def limits(self) -> np.ndarray:
        """:attr:`u_max` as n numbers, N·m, ``inf`` where a joint has none (every joint without ``u_max``)."""
        return np.full(self.n_joints, np.inf) if self.u_max is None else np.asarray(self.u_max, dtype=float)

    @cached_property
    def max_abs_u(self) -> np.ndarray:
        """Peak commanded |u| per trial and joint, N·m, shape (K, n)."""
        return self._torque_pass[0]

    @cached_property
    def sat_frac(self) -> np.ndarray:
        """Fraction of the samples of each trial where the drive saturates, |u| > u_max (+ :data:`SATURATION_TOL`),
        per trial and joint, shape (K, n), in [0, 1] (0 without a limit)."""
        return self._torque_pass[1] / self.u.shape[1]

    def max_abs(self, signal: str = "e_q") -> np.ndarray:
        """max_t |signal| per trial and joint, shape (K, n)."""
        return self.max_abs_all[:, SIGNALS.index(signal)]

    def rms(self, signal: str = "e_q") -> np.ndarray:
        """RMS over the trial per trial and joint, shape (K, n)."""
        return self.rms_all[:, SIGNALS.index(signal)]

    def long_columns(self) -> dict[str, np.ndarray]:
        """The columns of ``errors.parquet`` without the run keys, one row per (trial, k, joint):
        ``trial`` (1-based), ``k``, ``t`` (s), ``joint`` (1-based), ``e_q`` (rad), ``e_dq`` (rad/s),
        ``e_ddq`` (rad/s²), ``v`` (N·m), ``u`` (the commanded torque, N·m); each of shape (K·N·n,)."""
        K, _, N, n = self.errors.shape
        trial, k, joint = np.meshgrid(self.trial_numbers, np.arange(N), np.arange(1, n + 1), indexing="ij")
        columns = {"trial": trial.ravel().astype(np.int32), "k": k.ravel().astype(np.int32),
                   "t": np.broadcast_to(self.t[None, :, None], (K, N, n)).ravel(),
                   "joint": joint.ravel().astype(np.int8)}
        for i, name in enumerate(SIGNALS):
            columns[name] = self.errors[:, i].ravel()
        columns["v"] = self.v.ravel()
        columns["u"] = self.u.ravel()
        return columns

    def frame(self):
        """The long error table as a pandas DataFrame, equal to what ``errors.parquet`` holds:
        :meth:`long_columns` and the run keys (``learner``, ``scenario`` categorical, ``seed``)."""
        import pandas as pd

        frame = pd.DataFrame(self.long_columns())
        rows = len(frame)
        for key in ("learner", "scenario"):
            frame[key] = pd.Categorical.from_codes(np.zeros(rows, dtype=np.int8), categories=[str(self.keys[key])])
        frame["seed"] = np.full(rows, int(self.keys["seed"]), dtype=np.int64)
        return frame

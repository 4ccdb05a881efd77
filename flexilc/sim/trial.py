"""One trial of the closed loop: plant + feedback + reference on a time grid."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from flexilc.errors import ConfigError
from flexilc.plant.chain import torque_limits
from flexilc.reference.base import Reference
from flexilc.sim.feedback import LinearFeedback
from flexilc.sim.grid import TimeGrid
from flexilc.sim.kernel import trial_kernel


@dataclass(frozen=True)
class TrialResult:
    """What one trial produced on the grid.

    Attributes
    ----------
    x : ndarray, shape (N, 4n)
        State (q, dq, th, dth) at the samples, rad and rad/s.
    ddq : ndarray, shape (N, n)
        Link acceleration from the model at x(t_j) and v(t_j), rad/s².
    u : ndarray, shape (N, n)
        Commanded motor torque at the samples (feedback + v + feed-forward, before the drive's clip), N·m;
        the applied torque is :meth:`ClosedLoop.applied` of it.
    bad_sample : int
        −1 if the trial stayed admissible, else the first inadmissible sample index.
    """

    x: np.ndarray
    ddq: np.ndarray
    u: np.ndarray
    bad_sample: int

    @property
    def ok(self) -> bool:
        return self.bad_sample < 0


@dataclass(frozen=True)
class ClosedLoop:
    """The plant under its stabilising feedback, following a reference on a grid.

    Parameters
    ----------
    plant : object
        True plant parameters: a plant of :mod:`flexilc.plant` (``n_joints``, ``kernel_params()``,
        ``rest_state(q0)`` and a compiled ``accel``; ``u_max``, the drives' torque limits, N·m, if it has any).
    feedback : LinearFeedback
        Stabilising feedback u_1 (eq. 2).
    reference : Reference
        Desired link trajectory (a :class:`flexilc.reference.Reference` with a compiled ``evaluate``).
    grid : TimeGrid
        Sampling and integration grid.
    q_bound : float
        Admissible |q_i|, rad; a trial beyond it counts as diverged.
    feedforward : ndarray, shape (N, n), optional
        Torque added to u at every sample and held over the step like v, N·m: for instance the
        nominal model's gravity at q_d(t_j) (``feedback.gravity_compensation``). It is part of the
        feedback u_1 of eq. 2, not of the learning input.
    """

    plant: object
    feedback: LinearFeedback
    reference: Reference
    grid: TimeGrid
    q_bound: float = 20.0
    feedforward: np.ndarray | None = field(default=None, repr=False, compare=False)
    _packed: tuple = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        if not self.q_bound > 0:
            raise ConfigError(f"sim.q_bound must be > 0 rad, got {self.q_bound}")
        n = self.plant.n_joints
        if self.reference.n_joints != n or self.feedback.gains.shape != (5, n):
            raise ConfigError(f"plant has {n} joints but the reference has {self.reference.n_joints} "
                              f"and the feedback {self.feedback.gains.shape[1]}")
        trial_kernel(self.plant, self.reference)  # refuses a plant or a reference without a compiled kernel
        if self.feedforward is not None and np.shape(self.feedforward) != (self.grid.n_samples, n):
            raise ConfigError(f"feedforward must have shape {(self.grid.n_samples, n)}, got {np.shape(self.feedforward)}")
        u_max = np.array(torque_limits(getattr(self.plant, "u_max", None), n), dtype=np.float64)
        drive = np.ascontiguousarray(np.vstack([self.feedback.gains, u_max]), dtype=np.float64)
        object.__setattr__(self, "_packed", (self.plant.kernel_params(), drive, self.reference.kernel_params()))

    @property
    def n_joints(self) -> int:
        return self.plant.n_joints

    @property
    def u_max(self) -> np.ndarray:
        """The drives' torque limits, N·m, shape (n,), ``inf`` where a joint has none (the plant's ``u_max``)."""
        return self._packed[1][5].copy()

    @property
    def limited(self) -> bool:
        """Whether any drive has a finite torque limit."""
        return bool(np.any(np.isfinite(self._packed[1][5])))

    def applied(self, u: np.ndarray) -> np.ndarray:
        """The torque the drives apply for the commanded ``u`` (N·m, shape (..., n)): clip(u, −u_max, u_max)."""
        return np.clip(u, -self._packed[1][5], self._packed[1][5])

    @property
    def kernel_args(self) -> tuple:
        """(plant, drive, reference) parameters packed for the compiled kernels; the drive, shape (6, n), is the
        feedback gains (rows 0–4, :class:`LinearFeedback`) and the torque limits u_max (row 5, N·m, ``inf``: none)."""
        return self._packed

    def kernel_input(self, v: np.ndarray) -> np.ndarray:
        """The held input the kernels add to the feedback: v plus the feedforward, N·m, shape (N, n)."""
        v = np.ascontiguousarray(v, dtype=np.float64)
        return v if self.feedforward is None else np.ascontiguousarray(v + self.feedforward)

    def initial_state(self, delta=None) -> np.ndarray:
        """x(0): links at q_d(0) + δ, at rest, rotors deflected by gravity (MODEL.md), shape (4n,).

        ``delta`` (rad): None or empty for none, one number for every joint, or one per joint."""
        qd0 = self.reference.sample(np.zeros(1))[0][0]
        n = self.n_joints
        delta = np.zeros(n) if delta is None or len(delta) == 0 else np.broadcast_to(np.asarray(delta, dtype=float), (n,))
        return self.plant.rest_state(qd0 + delta)

    def simulate(self, x0: np.ndarray, v: np.ndarray, out: tuple | None = None) -> TrialResult:
        """Run one trial from ``x0`` (shape (4n,)) with learning input ``v`` (N·m, shape (N, n)).

        ``out``: the result's arrays (x (N, 4n), ddq (N, n), u (N, n), C-contiguous float64) to write
        into, for a caller that keeps every trial in one block (:func:`flexilc.run.driver.run_trials`);
        fresh ones when None."""
        N, n = self.grid.n_samples, self.n_joints
        if np.shape(v) != (N, n):
            raise ValueError(f"v must have shape {(N, n)}, got {np.shape(v)}")
        X, DDQ, U = (np.empty((N, 4 * n)), np.empty((N, n)), np.empty((N, n))) if out is None else out
        p, fb, ref_p = self._packed
        rk4_trial = trial_kernel(self.plant, self.reference)
        bad = rk4_trial(p, fb, ref_p, np.asarray(x0, dtype=np.float64), self.kernel_input(v), self.grid.dt,
                        float(self.q_bound), X, DDQ, U)
        return TrialResult(x=X, ddq=DDQ, u=U, bad_sample=int(bad))

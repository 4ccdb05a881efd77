"""Model-based ILC on the nonlinear arm: norm-optimal and steepest-descent (gradient) updates.

Both act on the link-angle error e_q and use the learner's own nominal closed loop,
linearised along its own simulation of the last trial's input (``linearize="every_trial"``) or
once, along the trial with v = 0 (``"once"``); the true plant stays unknown to them. The update
is v_{k+1} = v_k + γ·𝒬[Δv_k], with an optional zero-phase Q-filter 𝒬 on the change, which
keeps the measurement noise of e_q out of v (see README, "Noise").

Under torque limits (``constraints``, :mod:`flexilc.learners.limits`) the norm-optimal learner solves
the constrained update of :mod:`flexilc.learners.constrained` on the same model; the gradient learner
leaves the limits to the driver's clip.

References
----------
N. Amann, D. H. Owens, E. Rogers, "Iterative learning control for discrete-time systems with
exponential rate of convergence", IEE Proc. Control Theory Appl. 143(2), 1996 (norm-optimal).
D. H. Owens, "Iterative Learning Control: An Optimization Paradigm", Springer 2016, ch. 7
(steepest descent with exact line search).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from flexilc.errors import ConfigError, LearnerError
from flexilc.learners.constrained import TorqueQP, feedback_map
from flexilc.learners.limits import CLIP, DRIVE, OWN, check_constraints, clip_input
from flexilc.learners.q_filter import ZeroPhaseLowPass
from flexilc.learners.riccati import norm_optimal_step
from flexilc.sim.ltv import TrialModel, linearize_trial
from flexilc.sim.trial import ClosedLoop

LINEARIZE = ("every_trial", "once")


@dataclass
class ModelBasedILC:
    """Shared part of the model-based laws: the nominal model, its linearisation, gain and Q.

    Parameters
    ----------
    model : ClosedLoop
        The nominal closed loop the learner believes in (not the scenario's true plant).
    w_e : ndarray, shape (n,)
        Error weight per joint, 1/rad².
    linearize : str
        ``every_trial`` or ``once`` (see the module docstring).
    gain : float
        Relaxation γ of the update, in (0, 1].
    q_filter : ZeroPhaseLowPass or None
        Optional zero-phase low-pass on the input change.
    constraints : str
        ``auto``, ``on`` or ``off`` (:data:`flexilc.learners.limits.CONSTRAINTS`): whether the update
        keeps the commanded torque within the model's limits (``auto``: when it has any).

    Attributes
    ----------
    note : str or None
        What the last :meth:`next_input` wants the run record to say (the driver collects it), or None.
    """

    model: ClosedLoop
    w_e: np.ndarray
    linearize: str = "every_trial"
    gain: float = 1.0
    q_filter: ZeroPhaseLowPass | None = None
    constraints: str = "auto"
    order: int = field(default=1, init=False)
    note: str | None = field(default=None, init=False, repr=False, compare=False)
    _once: list = field(default_factory=list, init=False, repr=False, compare=False)

    def __post_init__(self):
        self.w_e = np.asarray(self.w_e, dtype=float).ravel()
        if self.w_e.size == 1:
            self.w_e = np.full(self.model.n_joints, self.w_e[0])
        if self.w_e.shape != (self.model.n_joints,) or not np.all(self.w_e >= 0) or not np.any(self.w_e > 0):
            raise ConfigError(f"learner.w_e must be one or {self.model.n_joints} weights ≥ 0, not all zero, "
                              f"got {self.w_e.tolist()}")
        if self.linearize not in LINEARIZE:
            raise ConfigError(f"learner.linearize must be one of {', '.join(LINEARIZE)}, got {self.linearize!r}")
        if not 0 < self.gain <= 1:
            raise ConfigError(f"learner.gain must be in (0, 1], got {self.gain}")
        check_constraints(self.constraints, self.model.limited)

    @property
    def limit_rule(self) -> str:
        """:data:`~flexilc.learners.limits.DRIVE` for ``constraints: off``, else the driver's
        :data:`~flexilc.learners.limits.CLIP` (see :mod:`flexilc.learners.limits`)."""
        return DRIVE if self.constraints == "off" else CLIP

    def model_for(self, v: np.ndarray) -> TrialModel:
        """The nominal model linearised for the trial that ran with input ``v`` (N·m, (N, n))."""
        if self.linearize == "once":
            if not self._once:
                self._once.append(linearize_trial(self.model, self.model.initial_state(), np.zeros_like(v),
                                                  accelerations=False))
            return self._once[0]
        return linearize_trial(self.model, self.model.initial_state(), v, accelerations=False)  # Φ, Γ: e_q only

    def step(self, model: TrialModel, e_q: np.ndarray) -> np.ndarray:
        """The input change for the measured link error ``e_q`` (rad, (N, n)); N·m, (N, n)."""
        raise NotImplementedError

    def next_input(self, past_inputs: Sequence[np.ndarray], past_errors: Sequence[np.ndarray]) -> np.ndarray:
        """v_{k+1} = v_k + γ·𝒬[Δv], Δv from :meth:`step` on the nominal model (see the class)."""
        v = past_inputs[0]
        return v + self.gain * self.change(self.model_for(v), past_errors[0][0])

    def change(self, model: TrialModel, e_q: np.ndarray) -> np.ndarray:
        """𝒬[Δv], the filtered change of :meth:`step` (N·m, (N, n)) for the link error ``e_q`` (rad, (N, n))."""
        dv = self.step(model, e_q)
        return self.q_filter(dv) if self.q_filter is not None else dv


@dataclass
class NormOptimalILC(ModelBasedILC):
    """Norm-optimal ILC: Δv minimises ‖e_{k+1}‖²_Wₑ + ‖Δv‖²_Wᵥ on the linearised nominal model.

    Parameters
    ----------
    w_dv : ndarray, shape (n,)
        Input-change weight per joint, 1/(N·m)², > 0. Smaller is faster and less robust.
    (the rest as :class:`ModelBasedILC`)

    Notes
    -----
    With ``constraints`` on (``auto`` and a model with torque limits) the change minimises the same
    cost with the linearised commanded torque u_k + F δx_j + Δv_j within ±u_max at every sample
    (:class:`~flexilc.learners.constrained.TorqueQP`). u_k is the model's own prediction: the commanded
    torque of the nominal model's run of v_k (the run it is linearised along; with ``linearize: once``
    a run of its own), never the true plant's. Then v_{k+1} = v_k + γ·Δv: γ scales the constrained
    step, which keeps it within the linearised limits (the box is convex and Δv = 0 lies in it when
    u_k does); the Q-filter filters the error the QP removes, not Δv (a filtered Δv could leave the
    box). Should the QP not be solved, the update is the unconstrained one, v_k + γ·𝒬[Δv], clipped
    by :func:`~flexilc.learners.limits.clip_input` against the model's feedback torque u_k − v_k,
    and :attr:`note` says so.
    """

    w_dv: np.ndarray = field(default_factory=lambda: np.array([1e-8, 1e-8]))
    _qp: TorqueQP | None = field(default=None, init=False, repr=False, compare=False)

    def __post_init__(self):
        super().__post_init__()
        self.w_dv = np.broadcast_to(np.asarray(self.w_dv, dtype=float), self.w_e.shape).copy()
        if not np.all(self.w_dv > 0):
            raise ConfigError(f"learner.w_dv must be > 0 per joint, got {self.w_dv.tolist()}")
        if self.limit_rule == OWN:
            nx = self.model.initial_state().shape[0]
            self._qp = TorqueQP(self.w_e, self.w_dv, feedback_map(self.model.feedback, nx), self.model.u_max)

    @property
    def limit_rule(self) -> str:
        """:data:`~flexilc.learners.limits.OWN` when the constraints are on and the model has limits."""
        return OWN if self.constraints != "off" and self.model.limited else super().limit_rule

    def next_input(self, past_inputs: Sequence[np.ndarray], past_errors: Sequence[np.ndarray]) -> np.ndarray:
        """v_{k+1}: as :meth:`ModelBasedILC.next_input`, or under the limits the constrained update (see Notes)."""
        self.note = None
        if self._qp is None:
            return super().next_input(past_inputs, past_errors)
        v, e_q = past_inputs[0], past_errors[0][0]
        model = self.model_for(v)
        u = model.trajectory.u if self.linearize == "every_trial" else self._commanded(v)
        solution = self._qp.solve(model, self.q_filter(e_q) if self.q_filter is not None else e_q, u)
        if solution.solved:
            return v + self.gain * solution.dv
        self.note = (f"the constrained update's QP was not solved ({solution.status}); "
                     "the input is the clipped unconstrained update")
        return clip_input(v + self.gain * self.change(model, e_q), u - v, self.model.u_max)

    def _commanded(self, v: np.ndarray) -> np.ndarray:
        """The commanded torque of the model's run of ``v`` (N·m, (N, n)); LearnerError if that run diverges."""
        result = self.model.simulate(self.model.initial_state(), v)
        if not result.ok:
            raise LearnerError(f"the model's trial diverged at t = {self.model.grid.t[result.bad_sample]:.4g} s")
        return result.u

    def step(self, model: TrialModel, e_q: np.ndarray) -> np.ndarray:
        """(GᵀWₑG + Wᵥ)⁻¹GᵀWₑ e_q by the Riccati recursion of :func:`flexilc.learners.riccati.norm_optimal_step`."""
        return norm_optimal_step(model, e_q, self.w_e, self.w_dv)


@dataclass
class GradientILC(ModelBasedILC):
    """Steepest-descent ILC: Δv = β·GᵀWₑ e_k, Gᵀ applied by the adjoint of the linearised model.

    Parameters
    ----------
    beta : float or None
        Step size, (N·m)²/rad² per unit weight; None chooses it by exact line search on the
        model, β = ‖g‖² / ‖G g‖²_Wₑ with g = GᵀWₑe (the β minimising the predicted error).
    (the rest as :class:`ModelBasedILC`)
    """

    beta: float | None = None

    def __post_init__(self):
        super().__post_init__()
        if self.beta is not None and not self.beta > 0:
            raise ConfigError(f"learner.beta must be > 0 or null (exact line search), got {self.beta}")

    def step(self, model: TrialModel, e_q: np.ndarray) -> np.ndarray:
        """β·GᵀWₑ e_q (see the class)."""
        g = model.adjoint(self.w_e * e_q)
        if self.beta is not None:
            return self.beta * g
        Gg = model.apply(g)
        denom = float(np.sum(self.w_e * Gg**2))
        return g * (float(np.sum(g**2)) / denom) if denom > 0 else np.zeros_like(g)

"""Dataclass schemas of every config group.

Registered in Hydra's ConfigStore by :func:`register`, they make a misspelt key or a
wrong type fail at composition with a message that names it. Values are checked for
physical sense later, when :mod:`flexilc.config.build` makes the core objects.
"""

from __future__ import annotations

import hashlib
import re
import uuid
from dataclasses import dataclass, field
from typing import Any

from hydra.core.config_store import ConfigStore
from omegaconf import OmegaConf


@dataclass
class PlantConfig:
    """One schema for every plant model; each ``model`` reads its own keys, SI units.

    ``two_link`` (eq. 25): m1, m2, L1, L2, g. ``planar_chain``: n, m, L, lc, I, g (per-link lists or
    one number for all). ``urdf``: robot (an example-robot-data name) or path, joints (names kept),
    q_locked. Every model: J, K, F1, Fm per joint (one number for all joints, or one per joint).
    A key set for another model is refused.
    """
    model: str = "two_link"
    m1: float | None = None
    m2: float | None = None
    L1: float | None = None
    L2: float | None = None
    g: float | None = None
    n: int | None = None
    m: list[float] | None = None
    L: list[float] | None = None
    lc: list[float] | None = None
    I: list[float] | None = None  # noqa: E741
    robot: str | None = None
    path: str | None = None
    joints: list[str] | None = None
    q_locked: list[float] | None = None
    J: list[float] | None = None
    K: list[float] | None = None
    F1: list[float] | None = None
    Fm: list[float] | None = None


@dataclass
class FeedbackConfig:
    """One schema for every feedback law; each law reads its own gains.

    ``law: link_pd`` (eq. 26) uses k1, k2, k3 and ``signs`` (``stabilising`` or ``printed``);
    ``law: motor_pd`` (eq. 3) uses kp and kd. Gains are per joint, SI units.
    ``gravity_compensation: true`` adds the nominal model's g(q_d(t_j)) to u, held over each step.
    """
    law: str = "link_pd"
    k1: list[float] | None = None
    k2: list[float] | None = None
    k3: list[float] | None = None
    signs: str = "stabilising"
    kp: list[float] | None = None
    kd: list[float] | None = None
    gravity_compensation: bool = False


@dataclass
class ErrorConfig:
    """Weights of the learning error ε = q·e_q + dq·e_dq + ddq·e_ddq."""
    q: float = 0.0
    dq: float = 0.0
    ddq: float = 1.0


@dataclass
class QFilterConfig:
    """Zero-phase Butterworth Q-filter in second-order sections (order 1 … 12 per pass); ``cutoff_hz: null`` switches it off."""
    cutoff_hz: float | None = None
    order: int = 2


@dataclass
class LearnerConfig:
    """One learning law, chosen by ``kind`` (the registry in :mod:`flexilc.config.build`).

    ``higher_order`` (eq. 7): ``order``, ``A`` and ``B`` (``order`` entries, each a number for
    both joints or one number per joint), ``error``, ``q_filter`` (on v), ``lead``.
    ``norm_optimal`` and ``gradient``: ``w_e`` (1/rad² per joint), ``w_dv`` (1/(N·m)², norm
    optimal), ``beta`` (gradient step, null = exact line search), ``linearize``
    (``every_trial`` or ``once``), ``gain`` and ``q_filter`` (on the input change).
    ``_target_``: a class of your own, built as ``cls(model=<nominal ClosedLoop>, **params)``
    when its constructor takes ``model``, else ``cls(**params)``.
    """
    name: str = "learner"
    kind: str = "higher_order"
    order: int = 1
    A: list[Any] = field(default_factory=lambda: [1.0])
    B: list[Any] = field(default_factory=lambda: [0.5])
    error: ErrorConfig = field(default_factory=ErrorConfig)
    q_filter: QFilterConfig = field(default_factory=QFilterConfig)
    lead: int = 0
    w_e: list[float] = field(default_factory=lambda: [1.0])
    w_dv: list[float] = field(default_factory=lambda: [1e-8])
    beta: float | None = None
    linearize: str = "every_trial"
    gain: float = 1.0
    _target_: str | None = None
    params: dict[str, Any] = field(default_factory=dict)


@dataclass
class NoiseConfig:
    """Standard deviations of the measurement noise on q (rad), dq (rad/s), ddq (rad/s²)."""
    q: float = 0.0
    dq: float = 0.0
    ddq: float = 0.0


@dataclass
class ScenarioConfig:
    name: str = "nominal"
    delta: list[float] = field(default_factory=lambda: [0.0])
    plant_factors: dict[str, float] = field(default_factory=dict)
    noise: NoiseConfig = field(default_factory=NoiseConfig)


@dataclass
class ReferenceConfig:
    """q_d(t) = q0 + amplitude (1 − cos ωt) up to t_end, then q_final; ``amplitude: null`` makes the move
    end exactly at q_final, amplitude = (q_final − q0) / (1 − cos ω t_end)."""
    q0: list[float] = field(default_factory=lambda: [-1.57, 2.967])
    amplitude: list[float] | None = field(default_factory=lambda: [0.916, -1.047])
    omega: float = 1.26
    t_end: float = 2.5
    q_final: list[float] = field(default_factory=lambda: [0.261, 0.8726])


@dataclass
class SimConfig:
    dt: float = 1e-3
    T: float = 3.0
    q_bound: float = 20.0
    memory_budget_gb: float | None = None


@dataclass
class OutputConfig:
    rerun: bool = True
    histories: str = "all"
    progress: str = "auto"


@dataclass
class DeriveConfig:
    """Zero-phase Butterworth low-pass of q before differentiating it (one pass: cut-off in Hz, order)."""
    cutoff_hz: float = 20.0
    order: int = 2


@dataclass
class MeasuredConfig:
    """How ``flexilc learn-step`` reads a measured trial (see flexilc/io/measured.py)."""
    derive: DeriveConfig = field(default_factory=DeriveConfig)
    resample: bool = False


@dataclass
class Config:
    plant: PlantConfig = field(default_factory=PlantConfig)
    feedback: FeedbackConfig = field(default_factory=FeedbackConfig)
    learner: LearnerConfig = field(default_factory=LearnerConfig)
    scenario: ScenarioConfig = field(default_factory=ScenarioConfig)
    reference: ReferenceConfig = field(default_factory=ReferenceConfig)
    sim: SimConfig = field(default_factory=SimConfig)
    output: OutputConfig = field(default_factory=OutputConfig)
    measured: MeasuredConfig = field(default_factory=MeasuredConfig)
    trials: int = 30
    seed: int = 0


@dataclass
class ParamRange:
    """One tuned parameter: values from ``low`` to ``high``, on a log scale if ``log``; an integer
    parameter (``integer: true``) steps by ``step``."""
    low: float = 0.0
    high: float = 1.0
    log: bool = False
    integer: bool = False
    step: int = 1


@dataclass
class TuneConfig:
    """A tuning study of ``flexilc tune`` (conf/tune/<name>.yaml, see :mod:`flexilc.apps.tune`).

    ``run``: the overrides of every run (learner, scenario, …). ``params``: override key -> range
    (``learner.B.0`` is the first entry of learner.B). Objective: the worst joint's max|e_q| at trial
    ``trial`` (rad), the largest over ``seeds``; a run that diverges scores ``diverged`` (rad).
    ``budget``: runs in the study (a resumed study runs what is left). ``preset``: the name of the
    experiment preset written with the best parameters.
    """
    run: list[str] = field(default_factory=list)
    params: dict[str, ParamRange] = field(default_factory=dict)
    trial: int = 10
    seeds: list[int] = field(default_factory=lambda: [0])
    diverged: float = 10.0
    budget: int = 100
    sampler_seed: int = 0
    preset: str = "tuned"


def register() -> None:
    """Put the schemas in Hydra's ConfigStore and the ``flexilc_uid`` resolver in OmegaConf (idempotent).

    ``${flexilc_uid:}`` is six random hex digits, fixed once per config (so a run's directory name
    is resolved once): two runs started in the same second still get different directories.
    """
    ConfigStore.instance().store(name="base_config", node=Config)
    if not OmegaConf.has_resolver("flexilc_uid"):
        OmegaConf.register_new_resolver("flexilc_uid", lambda: uuid.uuid4().hex[:6], use_cache=True)
    if not OmegaConf.has_resolver("flexilc_dirname"):
        OmegaConf.register_new_resolver("flexilc_dirname", job_dirname)


def job_dirname(overrides: str, limit: int = 80) -> str:
    """A sweep job's folder name from Hydra's ``override_dirname`` (``learner=x,seed=3``): characters
    other than letters, digits and ``._=,+-`` become ``-``; a name longer than ``limit`` is cut and ends
    in 8 hex digits of a hash of the whole, so it stays unique. No override gives ``defaults``."""
    safe = re.sub(r"[^A-Za-z0-9._=,+-]", "-", str(overrides)) or "defaults"
    if len(safe) > limit:
        safe = f"{safe[:limit - 9]}~{hashlib.sha1(safe.encode()).hexdigest()[:8]}"
    return safe


@dataclass
class ReproduceConfig:
    """conf/reproduce.yaml: what ``flexilc reproduce`` compares and how it judges."""
    families: dict[str, list[str]] = field(default_factory=dict)
    also_shown: dict[str, list[str]] = field(default_factory=dict)
    scenarios: list[str] = field(default_factory=list)
    shown_trials: list[int] = field(default_factory=lambda: [1, 2, 5, 10, 20, 30])
    threshold_rad: float = 0.08
    tail_window_s: list[float] = field(default_factory=lambda: [2.5, 3.0])

    @property
    def groups(self) -> dict[str, list[str]]:
        """Every learner group shown: the judged ``families`` and the ``also_shown`` ones."""
        return {**self.families, **self.also_shown}

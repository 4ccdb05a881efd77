"""Dataclass schemas of every config group.

Registered in Hydra's ConfigStore by :func:`register`, they make a misspelt key or a
wrong type fail at composition with a message that names it. Values are checked for
physical sense later, when :mod:`flexilc.config.build` makes the core objects.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Dict, List, Optional

from hydra.core.config_store import ConfigStore


@dataclass
class PlantConfig:
    """Two-link elastic-joint arm, SI units (see conf/plant/two_link_paper.yaml)."""
    model: str = "two_link"
    m1: float = 0.5
    m2: float = 0.5
    L1: float = 1.0
    L2: float = 0.8
    g: float = 9.8
    J: List[float] = field(default_factory=lambda: [5.0, 5.0])
    K: List[float] = field(default_factory=lambda: [1000.0, 1000.0])
    F1: List[float] = field(default_factory=lambda: [0.0, 0.0])
    Fm: List[float] = field(default_factory=lambda: [0.0, 0.0])


@dataclass
class FeedbackConfig:
    """One schema for every feedback law; each law reads its own gains.

    ``law: link_pd`` (eq. 26) uses k1, k2, k3 and ``signs`` (``stabilising`` or ``printed``);
    ``law: motor_pd`` (eq. 3) uses kp and kd. Gains are per joint, SI units.
    """
    law: str = "link_pd"
    k1: Optional[List[float]] = None
    k2: Optional[List[float]] = None
    k3: Optional[List[float]] = None
    signs: str = "stabilising"
    kp: Optional[List[float]] = None
    kd: Optional[List[float]] = None


@dataclass
class ErrorConfig:
    """Weights of the learning error ε = q·e_q + dq·e_dq + ddq·e_ddq."""
    q: float = 0.0
    dq: float = 0.0
    ddq: float = 1.0


@dataclass
class QFilterConfig:
    """Zero-phase Butterworth Q-filter; ``cutoff_hz: null`` switches it off."""
    cutoff_hz: Optional[float] = None
    order: int = 2


@dataclass
class LearnerConfig:
    """Eq. 7. ``A`` and ``B`` hold ``order`` entries, each a number (both joints) or a
    list with one number per joint."""
    name: str = "learner"
    order: int = 1
    A: List[Any] = field(default_factory=lambda: [1.0])
    B: List[Any] = field(default_factory=lambda: [0.5])
    error: ErrorConfig = field(default_factory=ErrorConfig)
    q_filter: QFilterConfig = field(default_factory=QFilterConfig)
    lead: int = 0


@dataclass
class NoiseConfig:
    """Standard deviations of the measurement noise on q (rad), dq (rad/s), ddq (rad/s²)."""
    q: float = 0.0
    dq: float = 0.0
    ddq: float = 0.0


@dataclass
class ScenarioConfig:
    name: str = "nominal"
    delta: List[float] = field(default_factory=lambda: [0.0, 0.0])
    plant_factors: Dict[str, float] = field(default_factory=dict)
    noise: NoiseConfig = field(default_factory=NoiseConfig)


@dataclass
class ReferenceConfig:
    q0: List[float] = field(default_factory=lambda: [-1.57, 2.967])
    amplitude: List[float] = field(default_factory=lambda: [0.916, -1.047])
    omega: float = 1.26
    t_end: float = 2.5
    q_final: List[float] = field(default_factory=lambda: [0.261, 0.8726])


@dataclass
class SimConfig:
    dt: float = 1e-3
    T: float = 3.0
    q_bound: float = 20.0


@dataclass
class OutputConfig:
    rerun: bool = True
    progress: str = "auto"


@dataclass
class Config:
    plant: PlantConfig = field(default_factory=PlantConfig)
    feedback: FeedbackConfig = field(default_factory=FeedbackConfig)
    learner: LearnerConfig = field(default_factory=LearnerConfig)
    scenario: ScenarioConfig = field(default_factory=ScenarioConfig)
    reference: ReferenceConfig = field(default_factory=ReferenceConfig)
    sim: SimConfig = field(default_factory=SimConfig)
    output: OutputConfig = field(default_factory=OutputConfig)
    trials: int = 30
    seed: int = 0


def register() -> None:
    """Put the schemas in Hydra's ConfigStore (idempotent)."""
    ConfigStore.instance().store(name="base_config", node=Config)


@dataclass
class ReproduceConfig:
    """conf/reproduce.yaml: what ``flexilc reproduce`` compares and how it judges."""
    families: Dict[str, List[str]] = field(default_factory=dict)
    scenarios: List[str] = field(default_factory=list)
    shown_trials: List[int] = field(default_factory=lambda: [1, 2, 5, 10, 20, 30])
    threshold_rad: float = 0.08
    tail_window_s: List[float] = field(default_factory=lambda: [2.5, 3.0])

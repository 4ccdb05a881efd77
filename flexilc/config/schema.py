"""Dataclass schemas of the run config and of every config group.

Registered in Hydra's ConfigStore by :func:`register`, they make a misspelt key or a
wrong type fail at composition with a message that names it. The plug-in groups (plant,
feedback, learner, reference) have their schemas in :mod:`flexilc.config.options`: one per
shipped option, and the group's, which each shipped YAML puts under its keys. Values are
checked for physical sense later, when :mod:`flexilc.config.build` makes the core objects.
"""

from __future__ import annotations

import dataclasses
import hashlib
import re
import typing
import uuid
from dataclasses import dataclass, field
from typing import Any

from hydra.core.config_store import ConfigStore
from omegaconf import OmegaConf

from flexilc.config.options import GROUP_SCHEMAS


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
class SimConfig:
    dt: float = 1e-3
    T: float = 3.0
    q_bound: float = 20.0
    memory_budget_gb: float | None = None


@dataclass
class OutputConfig:
    """``sinks``: name -> ``{_target_: a class, its parameters..., enabled: bool}``, the output sinks
    (flexilc/experiment/sinks.py); conf/config.yaml lists the shipped ones."""
    rerun: bool = True
    histories: str = "all"
    progress: str = "auto"
    sinks: dict[str, Any] = field(default_factory=dict)


@dataclass
class DeriveConfig:
    """Zero-phase Butterworth low-pass of q before differentiating it (one pass: cut-off in Hz, order)."""
    cutoff_hz: float = 20.0
    order: int = 2


@dataclass
class TopicsConfig:
    """The topics of a ROS 2 bag (flexilc/io/rosbag.py): both ``sensor_msgs/msg/JointState``; ``states`` gives q
    (position), dq (velocity) and u (effort) where present, ``input`` the applied learning input v as its effort."""
    states: str = "/joint_states"
    input: str = "/flexilc/v"


@dataclass
class MeasuredConfig:
    """How ``flexilc learn-step`` reads a measured trial (see flexilc/io/measured.py, flexilc/io/rosbag.py).

    ``jitter`` is the fraction of ``sim.dt`` a sample's time stamp may lie off its grid time; ``v_tol`` the
    largest difference, relative to the issued input's peak (at least 1 N·m), between a log's ``v`` and the
    input the state issued; ``joints`` the config's joints by name, in its order (None: the plant's names)."""
    derive: DeriveConfig = field(default_factory=DeriveConfig)
    resample: bool = False
    jitter: float = 0.1
    v_tol: float = 1e-6
    joints: list[str] | None = None
    topics: TopicsConfig = field(default_factory=TopicsConfig)


@dataclass
class IdentifyConfig:
    """``flexilc identify`` (flexilc/apps/identify.py): the plant entries to estimate (``params``: K, J, F1, Fm
    for every joint, or with a joint number, K2; m, m<i> masses), the fitted signals with the noise standard
    deviation each residual is divided by (``signals``; q rad, dq rad/s, ddq rad/s², u N·m), whether each
    trial's start offset is estimated (``offsets``), the largest condition number of the column-scaled
    Jacobian accepted (``max_condition``), the ±2σ half-width over the estimate beyond which an estimate is
    flagged as poorly identified (``flag_interval``) and the solver's budget of evaluations (``max_nfev``)."""
    params: list[str] = field(default_factory=lambda: ["K", "J", "F1", "Fm"])
    signals: dict[str, float] = field(default_factory=lambda: {"q": 1.0e-3})
    offsets: bool = True
    max_condition: float = 1.0e4
    flag_interval: float = 0.1
    max_nfev: int = 50


@dataclass
class RobustnessConfig:
    """``flexilc analyze``'s robustness map (conf/analyze.yaml, flexilc/analysis/robustness.py): off unless
    ``enabled``; each of ``params`` (``scenario.plant_factors`` keys) scaled by each of ``factors`` (> 0; × 1 is
    always a point), optionally the ``pair`` of two parameters varied together, ``trials`` predicted trials a point."""
    enabled: bool = False
    params: list[str] = field(default_factory=lambda: ["K", "J", "m"])
    factors: list[float] = field(default_factory=lambda: [0.5, 0.7, 1.4, 2.0])
    pair: list[str] = field(default_factory=list)
    trials: int = 10


@dataclass
class AnalyzeConfig:
    """What ``flexilc analyze`` adds to the nominal verdict (conf/analyze.yaml)."""
    robustness: RobustnessConfig = field(default_factory=RobustnessConfig)


@dataclass
class Config:
    plant: Any = None  # the plug-in groups: a shipped option's node has its group's schema (options.GROUP_SCHEMAS)
    feedback: Any = None
    learner: Any = None
    scenario: ScenarioConfig = field(default_factory=ScenarioConfig)
    reference: Any = None
    sim: SimConfig = field(default_factory=SimConfig)
    output: OutputConfig = field(default_factory=OutputConfig)
    measured: MeasuredConfig = field(default_factory=MeasuredConfig)
    analyze: AnalyzeConfig = field(default_factory=AnalyzeConfig)
    identify: IdentifyConfig = field(default_factory=IdentifyConfig)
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
    store = ConfigStore.instance()
    store.store(name="base_config", node=Config)
    for group, schema in GROUP_SCHEMAS.items():  # conf/<group>/*.yaml: ``defaults: [/schema/<group>@_here_, _self_]``
        store.store(group="schema", name=group, node=schema)
    if not OmegaConf.has_resolver("flexilc_uid"):
        OmegaConf.register_new_resolver("flexilc_uid", lambda: uuid.uuid4().hex[:6], use_cache=True)
    if not OmegaConf.has_resolver("flexilc_dirname"):
        OmegaConf.register_new_resolver("flexilc_dirname", job_dirname)


def known_keys() -> list[str]:
    """Every key of the run config, dotted (``learner``, ``learner.order``, …; a plug-in group's from its
    schema, :data:`flexilc.config.options.GROUP_SCHEMAS`), and ``experiment``: what a misspelt key is
    matched against."""
    def walk(schema, prefix):
        hints = typing.get_type_hints(schema)
        for f in dataclasses.fields(schema):
            yield prefix + f.name
            sub = GROUP_SCHEMAS.get(f.name) if schema is Config else hints[f.name]
            if dataclasses.is_dataclass(sub):
                yield from walk(sub, f"{prefix}{f.name}.")
    return [*walk(Config, ""), "experiment"]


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

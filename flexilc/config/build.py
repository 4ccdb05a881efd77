"""Turn a composed config into the core's objects, checking every value on the way.

Each builder raises :class:`flexilc.errors.ConfigError` with a message that names the
bad key and value; the command line prints it as one line and exits with status 2.
"""

from __future__ import annotations

import dataclasses
import importlib
import inspect
import typing
import warnings
from dataclasses import dataclass

import numpy as np
from omegaconf import DictConfig, OmegaConf

from flexilc.config.schema import Config
from flexilc.errors import ConfigError
from flexilc.feedback import LinearFeedback, link_pd, motor_pd
from flexilc.learners import ErrorSignal, GradientILC, HigherOrderILC, Learner, NormOptimalILC, ZeroPhaseLowPass
from flexilc.plant import TwoLinkElastic
from flexilc.reference import CosineReference
from flexilc.scenario import Scenario
from flexilc.sim import ClosedLoop, TimeGrid

PLANTS = {"two_link": TwoLinkElastic}


class Eq9Warning(UserWarning):
    """The learner's A_i do not sum to the identity (eq. 9)."""


def _plain(node):
    return OmegaConf.to_container(node, resolve=True) if isinstance(node, DictConfig) else node


def build_plant(cfg) -> TwoLinkElastic:
    params = dict(_plain(cfg))
    model = params.pop("model", "two_link")
    if model not in PLANTS:
        raise ConfigError(f"plant.model: unknown model {model!r} (known: {', '.join(PLANTS)})")
    return PLANTS[model](**params)


FEEDBACK_LAWS = {"link_pd": (link_pd, ("k1", "k2", "k3", "signs")), "motor_pd": (motor_pd, ("kp", "kd"))}


def build_feedback(cfg, n: int) -> LinearFeedback:
    params = _plain(cfg)
    if params["law"] not in FEEDBACK_LAWS:
        raise ConfigError(f"feedback.law: unknown law {params['law']!r} (known: {', '.join(FEEDBACK_LAWS)})")
    make, keys = FEEDBACK_LAWS[params["law"]]
    missing = [k for k in keys if params[k] is None]
    if missing:
        raise ConfigError(f"feedback.{missing[0]} is required by feedback.law={params['law']}")
    return make(*(params[k] for k in keys), n=n)


def _gain_rows(name: str, entries, order: int, n: int) -> np.ndarray:
    if len(entries) != order:
        raise ConfigError(f"learner.{name} has {len(entries)} entries but learner.order = {order}")
    rows = []
    for i, e in enumerate(entries):
        row = np.asarray(e, dtype=float).ravel()
        if row.size == 1:
            row = np.full(n, row[0])
        if row.size != n:
            raise ConfigError(f"learner.{name}[{i}] must be a number or {n} numbers, got {e}")
        rows.append(row)
    return np.stack(rows)


def _q_filter(c, grid: TimeGrid) -> ZeroPhaseLowPass | None:
    qf = c["q_filter"]
    return None if qf["cutoff_hz"] is None else ZeroPhaseLowPass(qf["cutoff_hz"], qf["order"], grid.dt)


def _higher_order(c, model: ClosedLoop) -> HigherOrderILC:
    n, grid = model.n_joints, model.grid
    if c["order"] < 1:
        raise ConfigError(f"learner.order must be ≥ 1, got {c['order']}")
    try:
        A = _gain_rows("A", c["A"], c["order"], n)
        B = _gain_rows("B", c["B"], c["order"], n)
    except (TypeError, ValueError) as exc:
        if isinstance(exc, ConfigError):
            raise
        raise ConfigError(f"learner.A and learner.B must hold numbers, got A = {c['A']}, B = {c['B']}") from exc
    if not 0 <= c["lead"] < grid.n_samples:
        raise ConfigError(f"learner.lead must be in [0, {grid.n_samples}) samples, got {c['lead']}")
    err = c["error"]
    learner = HigherOrderILC(A=A, B=B, error=ErrorSignal(err["q"], err["dq"], err["ddq"]),
                             q_filter=_q_filter(c, grid), lead=c["lead"])
    residual = learner.eq9_residual
    if np.any(np.abs(residual) > 1e-9):
        warnings.warn(f"learner {c['name']!r}: eq. 9 does not hold, sum(A) - 1 = {residual.tolist()} "
                      "(the law then has no integral action on the input)", Eq9Warning, stacklevel=3)
    return learner


def _model_based(cls, c, model: ClosedLoop, **extra):
    return cls(model=model, w_e=c["w_e"], linearize=c["linearize"], gain=c["gain"],
               q_filter=_q_filter(c, model.grid), **extra)


#: learner.kind -> builder(config dict, nominal closed loop). Add a law here, or name your own
#: class with ``_target_`` and leave this table alone.
LEARNERS = {
    "higher_order": _higher_order,
    "norm_optimal": lambda c, model: _model_based(NormOptimalILC, c, model, w_dv=c["w_dv"]),
    "gradient": lambda c, model: _model_based(GradientILC, c, model, beta=c["beta"]),
}


def _from_target(c, model: ClosedLoop) -> Learner:
    module, _, name = c["_target_"].rpartition(".")
    try:
        cls = getattr(importlib.import_module(module), name)
    except (ImportError, AttributeError, ValueError) as exc:  # hydra.utils.get_class would also log to stdout
        raise ConfigError(f"learner._target_: cannot import {c['_target_']!r}") from exc
    params = dict(c["params"])
    if "model" in inspect.signature(cls).parameters:
        params["model"] = model
    try:
        learner = cls(**params)
    except TypeError as exc:
        raise ConfigError(f"learner._target_ {c['_target_']}: {exc}") from None
    if not isinstance(learner, Learner):
        raise ConfigError(f"learner._target_ {c['_target_']} has no `order` and `next_input` (flexilc.learners.Learner)")
    return learner


def build_learner(cfg, model: ClosedLoop) -> Learner:
    """The learner of ``cfg`` (the learner group), with ``model`` its nominal closed loop."""
    c = _plain(cfg)
    if c.get("_target_"):
        return _from_target(c, model)
    if c["kind"] not in LEARNERS:
        raise ConfigError(f"learner.kind: unknown kind {c['kind']!r} (known: {', '.join(LEARNERS)})")
    return LEARNERS[c["kind"]](c, model)


def build_scenario(cfg) -> Scenario:
    c = _plain(cfg)
    noise = c["noise"]
    return Scenario(name=c["name"], delta=tuple(c["delta"]), plant_factors=c["plant_factors"],
                    noise_std=(noise["q"], noise["dq"], noise["ddq"]))


@dataclass(frozen=True)
class RunSetup:
    """Everything one run needs, built and checked.

    Attributes
    ----------
    nominal : ClosedLoop
        The model the learner was designed on (used by the analysis).
    loop : ClosedLoop
        The true closed loop of the scenario (plant factors applied).
    learner : Learner
    scenario : Scenario
    trials : int
    seed : int
    keys : dict
        Run keys stored with every result: learner, scenario, seed.
    """

    nominal: ClosedLoop
    loop: ClosedLoop
    learner: Learner
    scenario: Scenario
    trials: int
    seed: int
    keys: dict


def check_keys(cfg, schema=Config, prefix: str = "") -> None:
    """Reject keys that the schema does not know (Hydra lets ``+key=value`` add any key)."""
    hints = typing.get_type_hints(schema)
    known = {f.name for f in dataclasses.fields(schema)}
    for key in cfg.keys():
        if key not in known:
            raise ConfigError(f"unknown config key {prefix}{key} (known in {prefix.rstrip('.') or 'the run config'}: "
                              f"{', '.join(sorted(known))})")
        if dataclasses.is_dataclass(hints[key]):
            check_keys(cfg[key], hints[key], f"{prefix}{key}.")


def build_run(cfg) -> RunSetup:
    """Build and check everything in a composed run config."""
    check_keys(cfg)
    if cfg.trials < 1:
        raise ConfigError(f"trials must be ≥ 1, got {cfg.trials}")
    if cfg.seed < 0:
        raise ConfigError(f"seed must be ≥ 0 (a NumPy seed), got {cfg.seed}")
    grid = TimeGrid(dt=cfg.sim.dt, T=cfg.sim.T)
    plant = build_plant(cfg.plant)
    n = plant.n_joints
    if len(cfg.scenario.delta) != n:
        raise ConfigError(f"scenario.delta must have {n} entries, got {list(cfg.scenario.delta)}")
    feedback = build_feedback(cfg.feedback, n)
    reference = CosineReference(**_plain(cfg.reference))
    scenario = build_scenario(cfg.scenario)
    nominal = ClosedLoop(plant, feedback, reference, grid, q_bound=cfg.sim.q_bound)
    loop = ClosedLoop(plant.scaled(scenario.plant_factors), feedback, reference, grid, q_bound=cfg.sim.q_bound)
    learner = build_learner(cfg.learner, nominal)
    keys = {"learner": str(cfg.learner.name), "scenario": scenario.name, "seed": int(cfg.seed)}
    return RunSetup(nominal=nominal, loop=loop, learner=learner, scenario=scenario,
                    trials=int(cfg.trials), seed=int(cfg.seed), keys=keys)

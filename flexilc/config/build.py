"""Turn a composed config into the core's objects, checking every value on the way.

Each builder raises :class:`flexilc.errors.ConfigError` with a message that names the
bad key and value; the command line prints it as one line and exits with status 2.
"""

from __future__ import annotations

import dataclasses
import functools
import importlib
import inspect
import types
import typing

import numpy as np
from omegaconf import DictConfig, OmegaConf

from flexilc.analysis.rk4_limit import loop_step_limit
from flexilc.angles import check_radians
from flexilc.config.schema import Config, LearnerConfig
from flexilc.errors import ConfigError
from flexilc.learners import ErrorSignal, GradientILC, HigherOrderILC, Learner, NormOptimalILC, ZeroPhaseLowPass
from flexilc.plant import PLANTS
from flexilc.reference.cosine import CosineReference
from flexilc.run.memory import STREAMED_TRIALS, budget_bytes, check_memory, run_estimate
from flexilc.run.scenario import Scenario
from flexilc.sim import ClosedLoop, TimeGrid
from flexilc.sim.feedback import LinearFeedback, link_pd, motor_pd


def _plain(node):
    return OmegaConf.to_container(node, resolve=True) if isinstance(node, DictConfig) else node


def build_plant(cfg):
    """The plant of the plant group: ``PLANTS[plant.model]`` called with the keys that are set."""
    params = {k: v for k, v in dict(_plain(cfg)).items() if v is not None}
    model = params.pop("model", "two_link")
    if model not in PLANTS:
        raise ConfigError(f"plant.model: unknown model {model!r} (known: {', '.join(PLANTS)})")
    make = PLANTS[model]
    accepted = inspect.signature(make).parameters
    for key in params:
        if key not in accepted:
            raise ConfigError(f"plant.{key} is not a parameter of plant.model={model} "
                              f"(its parameters: {', '.join(k for k in accepted if not k.startswith('_'))})")
    missing = [k for k, par in accepted.items() if par.default is inspect.Parameter.empty and k not in params]
    if missing:
        raise ConfigError(f"plant.{missing[0]} is required by plant.model={model}")
    return make(**params)


FEEDBACK_LAWS = {"link_pd": (link_pd, ("k1", "k2", "k3", "signs")), "motor_pd": (motor_pd, ("kp", "kd"))}


def build_feedback(cfg, n: int) -> LinearFeedback:
    params = dict(_plain(cfg))
    params.pop("gravity_compensation", None)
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
    return HigherOrderILC(A=A, B=B, error=ErrorSignal(err["q"], err["dq"], err["ddq"]),
                          q_filter=_q_filter(c, grid), lead=c["lead"])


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


class _ReadKeys(dict):
    """A learner config that records the keys its builder reads."""

    def __init__(self, values: dict):
        super().__init__(values)
        self.read: set[str] = set()

    def __getitem__(self, key):
        self.read.add(key)
        return super().__getitem__(key)

    def get(self, key, default=None):
        self.read.add(key)
        return super().get(key, default)


def build_learner(cfg, model: ClosedLoop) -> tuple[Learner, str | None]:
    """The learner of ``cfg`` (the learner group), with ``model`` its nominal closed loop, and a warning
    naming the keys a built-in ``kind`` ignores (set away from the schema's defaults, never read by its
    builder, e.g. ``learner.B`` for ``kind: norm_optimal``), or None. A ``_target_`` class reads
    ``params`` only, as documented, whatever learner group it is named on top of: no warning."""
    c = _plain(cfg)
    if c.get("_target_"):
        return _from_target(c, model), None
    if c["kind"] not in LEARNERS:
        raise ConfigError(f"learner.kind: unknown kind {c['kind']!r} (known: {', '.join(LEARNERS)})")
    reads = _ReadKeys(c)
    learner = LEARNERS[c["kind"]](reads, model)
    defaults = dataclasses.asdict(LearnerConfig())
    ignored = [k for k, v in c.items() if k not in reads.read and k not in ("name", "kind") and v != defaults[k]]
    if not ignored:
        return learner, None
    read = ", ".join(k for k in c if k in reads.read)
    return learner, (f"learner.kind={c['kind']} ignores {', '.join(f'learner.{k}' for k in ignored)} "
                     f"(it reads {read})")


def build_scenario(cfg, n: int) -> Scenario:
    c = _plain(cfg)
    noise = c["noise"]
    delta = tuple(c["delta"]) * (n if len(c["delta"]) == 1 else 1)
    return Scenario(name=c["name"], delta=delta, plant_factors=c["plant_factors"],
                    noise_std=(noise["q"], noise["dq"], noise["ddq"]))


def _is_number_list(hint) -> bool:
    """Whether a schema type is ``list[float]`` (or ``list[float] | None``)."""
    args = typing.get_args(hint) if isinstance(hint, types.UnionType) else (hint,)
    return any(typing.get_origin(a) is list and typing.get_args(a) == (float,) for a in args)


@functools.cache
def _fields(schema) -> tuple[dict, frozenset]:
    """The type hints and field names of a schema dataclass (read once per class)."""
    return typing.get_type_hints(schema), frozenset(f.name for f in dataclasses.fields(schema))


def check_keys(cfg, schema=Config, prefix: str = "") -> None:
    """Reject keys that the schema does not know (Hydra lets ``+key=value`` add any key), and nested
    lists where the schema wants a flat list of numbers (OmegaConf lets ``key=[[1,2]]`` through)."""
    hints, known = _fields(schema)
    for key in cfg.keys():
        if key not in known:
            raise ConfigError(f"unknown config key {prefix}{key} (known in {prefix.rstrip('.') or 'the run config'}: "
                              f"{', '.join(sorted(known))})")
        if dataclasses.is_dataclass(hints[key]):
            check_keys(cfg[key], hints[key], f"{prefix}{key}.")
        elif _is_number_list(hints[key]) and cfg[key] is not None:
            values = list(cfg[key])
            if any(not isinstance(v, (int, float)) or isinstance(v, bool) for v in values):
                raise ConfigError(f"{prefix}{key} must be a flat list of numbers, got {_plain(cfg[key])}")


def run_keys(cfg) -> dict:
    """The keys stored with every result of a run: ``learner`` and ``scenario`` (their names) and ``seed``."""
    return {"learner": str(cfg.learner.name), "scenario": str(cfg.scenario.name), "seed": int(cfg.seed)}


def _checked_grid(cfg) -> TimeGrid:
    """The checks that need no plant (keys, trials, seed, the size of one trial), then the time grid."""
    check_keys(cfg)
    if cfg.trials < 1:
        raise ConfigError(f"trials must be ≥ 1, got {cfg.trials}")
    if cfg.seed < 0:
        raise ConfigError(f"seed must be ≥ 0 (a NumPy seed), got {cfg.seed}")
    if cfg.sim.dt > 0 and cfg.sim.T > 0:  # before the grid allocates its N samples
        check_memory(cfg.sim.T / cfg.sim.dt * 8 * 16, budget_bytes(cfg.sim.memory_budget_gb),
                     f"one trial at sim.dt = {cfg.sim.dt:g} s over sim.T = {cfg.sim.T:g} s", "raise sim.dt or shorten sim.T")
    return TimeGrid(dt=cfg.sim.dt, T=cfg.sim.T)


def check_step(loop: ClosedLoop, limit: tuple[float, float]) -> None:
    """Refuse a ``sim.dt`` at which RK4 turns a decaying mode of ``loop`` into a growing one (the run
    would "diverge" in trial 1 on a stable loop), with the limit and, for a step given in ms, the value
    in seconds. ``limit``: the loop's (largest stable step, s; fastest mode, rad/s), see
    :func:`flexilc.analysis.rk4_limit.loop_step_limit`."""
    dt, (largest, fastest) = loop.grid.dt, limit
    if dt > largest:
        meant = f"; sim.dt is in seconds: did you mean {dt / 1000:g}?" if dt / 1000 <= largest else ""
        raise ConfigError(f"sim.dt = {dt:g} s is beyond the RK4 stability limit of this closed loop, {largest:.3g} s "
                          f"(its fastest mode is {fastest:.4g} rad/s){meant}")


def _parts(cfg, grid: TimeGrid, plant, feedforward: bool = True, step_limit=loop_step_limit) -> dict:
    """Check every value that needs the plant and build the run's parts on ``plant``: the nominal and
    true closed loops, the learner, the scenario and the warnings (``feedforward=False`` leaves out
    the gravity feed-forward, which only running needs; ``step_limit(loop)`` gives the RK4 limit)."""
    n = plant.n_joints
    check_memory(run_estimate(STREAMED_TRIALS, grid.n_samples, n), budget_bytes(cfg.sim.memory_budget_gb),
                 f"a run streaming trials of {grid.n_samples} samples × {n} joints", "raise sim.dt or shorten sim.T")
    if len(cfg.scenario.delta) not in (1, n):
        raise ConfigError(f"scenario.delta must have 1 or {n} entries, got {list(cfg.scenario.delta)}")
    feedback = build_feedback(cfg.feedback, n)
    reference = CosineReference(**_plain(cfg.reference))
    if reference.n_joints != n:
        raise ConfigError(f"the plant has {n} joints but reference.q0 has {reference.n_joints} entries "
                          "(set reference.q0 and reference.q_final, or use an experiment preset for this arm)")
    scenario = build_scenario(cfg.scenario, n)
    gravity = None
    if feedforward and cfg.feedback.gravity_compensation:  # the controller's model of gravity: the nominal plant's
        gravity = np.stack([plant.gravity(q) for q in reference.sample(grid.t)[0]])
    nominal = ClosedLoop(plant, feedback, reference, grid, q_bound=cfg.sim.q_bound, feedforward=gravity)
    loop = ClosedLoop(plant.scaled(scenario.plant_factors), feedback, reference, grid, q_bound=cfg.sim.q_bound,
                      feedforward=gravity)
    for key in ("q0", "q_final"):  # after ClosedLoop has checked sim.q_bound itself
        check_radians(getattr(reference, key), cfg.sim.q_bound, f"reference.{key}")
    check_radians(reference.sample(grid.t)[0], cfg.sim.q_bound, "reference.amplitude: q_d(t)")
    check_step(loop, step_limit(loop))
    learner, ignored = build_learner(cfg.learner, nominal)
    notes = [ignored] if ignored else []
    residual = getattr(learner, "eq9_residual", np.zeros(1))
    if np.any(np.abs(residual) > 1e-9):
        notes.append(f"learner {cfg.learner.name!r}: eq. 9 does not hold, sum(A) - 1 = {residual.tolist()} "
                     "(the law then has no integral action on the input)")
    return {"nominal": nominal, "loop": loop, "learner": learner, "scenario": scenario, "warnings": tuple(notes)}


def build_run(cfg) -> dict:
    """Build and check everything in a composed run config: the fields of a
    :class:`flexilc.experiment.experiment.Experiment` (``Experiment.from_config`` assembles them), as a dict."""
    grid = _checked_grid(cfg)
    parts = _parts(cfg, grid, build_plant(cfg.plant))
    return dict(parts, trials=int(cfg.trials), seed=int(cfg.seed), keys=run_keys(cfg), config=cfg,
                memory_budget_gb=cfg.sim.memory_budget_gb)


def check_run(cfg, cache: dict) -> None:
    """Every check of :func:`build_run`, cheaply, for the jobs of a sweep before the first one starts.

    What does not change from job to job is computed once and kept in ``cache`` (the caller's, one
    per sweep): the plant per distinct plant config (a URDF arm takes about a second to load) and
    the RK4 step limit per distinct closed loop (plant, feedback, reference, plant factors, sim.T).
    The gravity feed-forward, which no check needs, is left out. Raises ConfigError as
    :func:`build_run` would.
    """
    grid = _checked_grid(cfg)
    plant_key = repr(_plain(cfg.plant))
    if plant_key not in cache:
        cache[plant_key] = build_plant(cfg.plant)
    loop_key = repr([plant_key, *(_plain(c) for c in (cfg.feedback, cfg.reference, cfg.scenario.plant_factors)), cfg.sim.T])

    def step_limit(loop):
        if loop_key not in cache:
            cache[loop_key] = loop_step_limit(loop)
        return cache[loop_key]
    _parts(cfg, grid, cache[plant_key], feedforward=False, step_limit=step_limit)

"""Turn a composed config into the core's objects, checking every value on the way.

Each builder raises :class:`flexilc.errors.ConfigError` with a message that names the
bad key and value; the command line prints it as one line and exits with status 2.
The plug-in groups' objects (plant, feedback law, learner, reference) are made by one factory,
:func:`instantiate`: a shipped option's ``target`` (:mod:`flexilc.config.options`) or a node's own
``_target_``, called with the option's keys and what flexilc passes (``model``, ``n``) that it takes.
"""

from __future__ import annotations

import copy
import dataclasses
import functools
import importlib
import inspect
import types
import typing
from collections import OrderedDict

import numpy as np
from omegaconf import DictConfig, OmegaConf

from flexilc.analysis.feasibility import feasibility
from flexilc.analysis.feasibility import warning as feasibility_warning
from flexilc.analysis.feedback_check import feedback_check
from flexilc.analysis.feedback_check import warning as feedback_warning
from flexilc.analysis.rk4_limit import loop_step_limit
from flexilc.angles import check_radians
from flexilc.config.options import FEEDBACK_LAWS, GROUP_SCHEMAS, LEARNERS, PLANTS, REFERENCES
from flexilc.config.schema import Config
from flexilc.errors import ConfigError
from flexilc.learners import ErrorSignal, GradientILC, HigherOrderILC, Learner, NormOptimalILC, ZeroPhaseLowPass
from flexilc.learners.limits import check_constraints
from flexilc.run.memory import STREAMED_TRIALS, budget_bytes, check_memory, run_estimate
from flexilc.run.scenario import Scenario
from flexilc.sim import ClosedLoop, TimeGrid
from flexilc.sim.feedback import LinearFeedback


def _plain(node):
    return OmegaConf.to_container(node, resolve=True) if isinstance(node, DictConfig) else node


def _group_node(cfg, group: str) -> dict:
    """The node of a plug-in group as a plain dict. A shipped option's node that came without the group's
    schema (a YAML without the schema line of conf/<group>/*.yaml, a saved run's ``.hydra/config.yaml``)
    is put on the schema first, for its defaults and types; a ``_target_`` node is taken as it is."""
    if isinstance(cfg, DictConfig) and not cfg.get("_target_") and not dataclasses.is_dataclass(OmegaConf.get_type(cfg)):
        cfg = OmegaConf.merge(OmegaConf.structured(GROUP_SCHEMAS[group]), cfg)
    return dict(_plain(cfg))


def resolve(target: str, where: str):
    """The class or function at the dotted path ``target``; ``where`` names it in the error."""
    module, _, name = target.rpartition(".")
    try:
        return getattr(importlib.import_module(module), name)
    except (ImportError, AttributeError, ValueError) as exc:  # hydra.utils.get_class would also log to stdout
        raise ConfigError(f"{where}: cannot import {target!r}") from exc


def instantiate(target: str, kwargs: dict, group: str, where: str, plugin: bool = False, **context):
    """``target`` (a dotted path, as a ``_target_``) called with the config keys ``kwargs`` and those of
    ``context`` (``model``, ``n``: what flexilc passes) that it takes as parameters.

    Parameters
    ----------
    target : str
        A class or function, ``module.name``.
    kwargs : dict
        Its arguments from the config node of ``group`` (``plant``, ``learner``, …).
    where : str
        How the config named it, for the errors: ``plant.model=urdf``, ``learner._target_=my_pkg.MyLaw``.
    plugin : bool
        A class of the user's: a TypeError it raises is a ConfigError too, as a wrong argument would be.

    Raises
    ------
    ConfigError
        ``<group>.<key> is not a parameter of <where> (its parameters: …)`` for a key it has no
        parameter for, ``<group>.<key> is required by <where>`` for a parameter without a default that
        is missing, or ``<where>: cannot import …``.
    """
    make = resolve(target, f"{group}._target_" if plugin else where)
    try:
        params = inspect.signature(make).parameters
    except (TypeError, ValueError):  # no signature to check: the call says what is wrong
        params = None
    if params is not None and not any(p.kind is p.VAR_KEYWORD for p in params.values()):
        own = [k for k in params if not k.startswith("_") and k not in context]
        for key in kwargs:
            if key not in own:
                raise ConfigError(f"{group}.{key} is not a parameter of {where} (its parameters: {', '.join(own)})")
    args = {**kwargs, **{k: v for k, v in context.items() if params is None or k in params}}
    if params is not None:
        required = [k for k, p in params.items() if p.default is p.empty and k not in args
                    and p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY)]
        if required:
            raise ConfigError(f"{group}.{required[0]} is required by {where}")
    if not plugin:
        return make(**args)
    try:
        return make(**args)
    except TypeError as exc:
        raise ConfigError(f"{where}: {exc}") from None


def _plugin(c: dict, group: str, **context):
    """The object of a plug-in node (``_target_`` and its arguments, in ``c``) of ``group``."""
    target = c.pop("_target_")
    return instantiate(target, c, group, f"{group}._target_={target}", plugin=True, **context)


def build_plant(cfg):
    """The plant of the plant group: a shipped ``plant.model`` (:data:`flexilc.config.options.PLANTS`)
    called with the keys that are set (a key left null takes the plant's default), or the node's ``_target_``."""
    c = _group_node(cfg, "plant")
    if c.get("_target_"):
        return _plugin(c, "plant")
    params = {k: v for k, v in c.items() if v is not None}
    model = params.pop("model")
    if model not in PLANTS:
        raise ConfigError(f"plant.model: unknown model {model!r} (known: {', '.join(PLANTS)})")
    return instantiate(PLANTS[model].target, params, "plant", f"plant.model={model}")


def build_feedback(cfg, n: int, **context) -> LinearFeedback:
    """The feedback law of the feedback group for ``n`` joints: a shipped ``feedback.law``
    (:data:`flexilc.config.options.FEEDBACK_LAWS`), or the node's ``_target_``, a function taking the
    law's keys and ``n`` that returns a :class:`~flexilc.sim.feedback.LinearFeedback`. Those of ``context``
    (``plant``, the nominal plant, and ``q_start``, q_d(0), rad) that it takes are passed too."""
    c = _group_node(cfg, "feedback")
    c.pop("gravity_compensation", None)  # the build's (see _parts), not the law's
    if c.get("_target_"):
        law = _plugin(c, "feedback", n=n, **context)
        if not isinstance(law, LinearFeedback):
            raise ConfigError(f"feedback._target_ must return a flexilc.sim.feedback.LinearFeedback, got {type(law).__name__}")
        return law
    if c["law"] not in FEEDBACK_LAWS:
        raise ConfigError(f"feedback.law: unknown law {c['law']!r} (known: {', '.join(FEEDBACK_LAWS)})")
    option = FEEDBACK_LAWS[c["law"]]
    missing = [k for k in option.keys() if c[k] is None]
    if missing:
        raise ConfigError(f"feedback.{missing[0]} is required by feedback.law={c['law']}")
    return instantiate(option.target, {k: c[k] for k in option.keys()}, "feedback", f"feedback.law={c['law']}", n=n,
                       **context)


def feedback_text(cfg) -> str:
    """The feedback group's law and the gains its config gives, for a warning:
    ``feedback.law=link_pd (k1=[100.0], k2=[10.0], k3=[200.0])``."""
    c = _group_node(cfg, "feedback")
    if c.get("_target_"):
        where, keys = f"feedback._target_={c['_target_']}", [k for k in c if k not in ("_target_", "gravity_compensation")]
    else:
        where, keys = f"feedback.law={c['law']}", list(FEEDBACK_LAWS[c["law"]].keys())
    return f"{where} ({', '.join(f'{k}={c[k]}' for k in keys)})"


def build_reference(cfg, n: int, T: float):
    """The reference of the reference group for an arm of ``n`` joints and a trial of ``T`` s, and a warning
    naming the keys its ``kind`` ignores (set away from the group schema's defaults, e.g. ``reference.omega``
    for ``kind: septic``), or None.

    A shipped ``reference.kind`` (:data:`flexilc.config.options.REFERENCES`) is called with its keys and
    those of ``n`` and ``T`` it takes (the table and the waypoints, which check the joints and the horizon
    themselves); a node's ``_target_`` makes a :class:`flexilc.reference.Reference` from its keys."""
    c = _group_node(cfg, "reference")
    if c.get("_target_"):
        reference = _plugin(c, "reference")
        if getattr(reference, "n_joints", None) != n:
            raise ConfigError(f"the plant has {n} joints but the reference {type(reference).__name__} has "
                              f"{getattr(reference, 'n_joints', None)}")
        return reference, None
    if c["kind"] not in REFERENCES:
        raise ConfigError(f"reference.kind: unknown kind {c['kind']!r} (known: {', '.join(REFERENCES)})")
    option = REFERENCES[c["kind"]]
    reads = option.keys()
    reference = instantiate(option.target, {k: c[k] for k in reads}, "reference", f"reference.kind={c['kind']}",
                            n=n, T=T)
    if reference.n_joints != n:
        raise ConfigError(f"the plant has {n} joints but reference.q0 has {reference.n_joints} entries "
                          "(set reference.q0 and reference.q_final, or use an experiment preset for this arm)")
    return reference, _ignored_keys("reference", c, option)


def _ignored_keys(group: str, c: dict, option) -> str | None:
    """The warning naming the keys of the group node ``c`` that its shipped ``option`` does not read, set away
    from the group schema's defaults (``learner.B`` for ``kind: norm_optimal``), or None."""
    reads = option.keys()
    defaults = dataclasses.asdict(GROUP_SCHEMAS[group]())
    ignored = [k for k, v in c.items() if k not in reads and k not in (option.select, *option.group_keys)
               and v != defaults[k]]
    if not ignored:
        return None
    return (f"{group}.{option.select}={c[option.select]} ignores {', '.join(f'{group}.{k}' for k in ignored)} "
            f"(it reads {', '.join(reads)})")


def check_reference_angles(cfg, reference, grid: TimeGrid, q_bound: float) -> None:
    """Refuse a reference beyond ``sim.q_bound`` (degrees instead of rad?): the shipped option's angle keys
    one by one (``reference.q0``, ``reference.q_final``, ``reference.waypoints``), then q_d(t) over the grid
    (named by the option's motion key: ``reference.amplitude: q_d(t)``, ``reference.path: q_d(t)``)."""
    c = _group_node(cfg, "reference")
    option = None if c.get("_target_") else REFERENCES.get(c["kind"])
    for key in option.angle_keys if option else ():
        check_radians(c[key], q_bound, f"reference.{key}")
    where = f"reference.{option.motion_key}: q_d(t)" if option else "reference: q_d(t)"
    check_radians(reference.sample(grid.t)[0], q_bound, where)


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


def _q_filter(qf: dict, grid: TimeGrid) -> ZeroPhaseLowPass | None:
    return None if qf["cutoff_hz"] is None else ZeroPhaseLowPass(qf["cutoff_hz"], qf["order"], grid.dt)


def higher_order(model: ClosedLoop, order: int, A: list, B: list, error: dict, q_filter: dict, lead: int,
                 constraints: str = "auto") -> HigherOrderILC:
    """The eq. 7 law of ``learner.kind=higher_order`` (:class:`flexilc.config.options.HigherOrderLearner`)
    on the nominal closed loop ``model``: ``A`` and ``B`` as (order, n) gains, ``error`` {q, dq, ddq}
    weights, ``q_filter`` {cutoff_hz (Hz or None), order}, ``lead`` (samples), ``constraints``
    (:func:`flexilc.learners.limits.check_constraints`)."""
    n, grid = model.n_joints, model.grid
    check_constraints(constraints, model.limited)
    if order < 1:
        raise ConfigError(f"learner.order must be ≥ 1, got {order}")
    try:
        A_rows = _gain_rows("A", A, order, n)
        B_rows = _gain_rows("B", B, order, n)
    except (TypeError, ValueError) as exc:
        if isinstance(exc, ConfigError):
            raise
        raise ConfigError(f"learner.A and learner.B must hold numbers, got A = {A}, B = {B}") from exc
    if not 0 <= lead < grid.n_samples:
        raise ConfigError(f"learner.lead must be in [0, {grid.n_samples}) samples, got {lead}")
    return HigherOrderILC(A=A_rows, B=B_rows, error=ErrorSignal(error["q"], error["dq"], error["ddq"]),
                          q_filter=_q_filter(q_filter, grid), lead=lead, constraints=constraints)


def norm_optimal(model: ClosedLoop, q_filter: dict, w_e: list, w_dv: list, linearize: str, gain: float,
                 constraints: str = "auto") -> NormOptimalILC:
    """The law of ``learner.kind=norm_optimal`` (:class:`flexilc.config.options.NormOptimalLearner`):
    :class:`~flexilc.learners.NormOptimalILC` on ``model``, ``q_filter`` as for :func:`higher_order`."""
    return NormOptimalILC(model=model, w_e=w_e, linearize=linearize, gain=gain, q_filter=_q_filter(q_filter, model.grid),
                          w_dv=w_dv, constraints=constraints)


def gradient(model: ClosedLoop, q_filter: dict, w_e: list, beta: float | None, linearize: str, gain: float,
             constraints: str = "auto") -> GradientILC:
    """The law of ``learner.kind=gradient`` (:class:`flexilc.config.options.GradientLearner`):
    :class:`~flexilc.learners.GradientILC` on ``model``, ``q_filter`` as for :func:`higher_order`."""
    return GradientILC(model=model, w_e=w_e, linearize=linearize, gain=gain, q_filter=_q_filter(q_filter, model.grid),
                       beta=beta, constraints=constraints)


def build_learner(cfg, model: ClosedLoop) -> tuple[Learner, str | None]:
    """The learner of ``cfg`` (the learner group), with ``model`` its nominal closed loop, and a warning
    naming the keys a shipped ``kind`` ignores (set away from the group schema's defaults and not keys of
    that kind, e.g. ``learner.B`` for ``kind: norm_optimal``), or None.

    A ``_target_`` class (:class:`~flexilc.learners.Learner`) gets ``params`` where the node has them (a
    shipped option's node, ``learner._target_=my_pkg.MyLaw +learner.params.gain=3``), else every key of
    its own option but ``_target_`` and ``name``; and ``model`` when it takes one. No warning."""
    c = _group_node(cfg, "learner")
    if c.get("_target_"):
        c = {"_target_": c["_target_"], **(c["params"] if "params" in c else
                                           {k: v for k, v in c.items() if k not in ("_target_", "name")})}
        target = c["_target_"]
        learner = _plugin(c, "learner", model=model)
        if not isinstance(learner, Learner):
            raise ConfigError(f"learner._target_ {target} has no `order` and `next_input` (flexilc.learners.Learner)")
        return learner, None
    if c["kind"] not in LEARNERS:
        raise ConfigError(f"learner.kind: unknown kind {c['kind']!r} (known: {', '.join(LEARNERS)})")
    option = LEARNERS[c["kind"]]
    reads = option.keys()
    learner = instantiate(option.target, {k: c[k] for k in reads}, "learner", f"learner.kind={c['kind']}", model=model)
    return learner, _ignored_keys("learner", c, option)


def build_scenario(cfg, n: int) -> Scenario:
    c = _plain(cfg)
    noise = c["noise"]
    delta = tuple(c["delta"]) * (n if len(c["delta"]) == 1 else 1)
    return Scenario(name=c["name"], delta=delta, plant_factors=c["plant_factors"],
                    noise_std=(noise["q"], noise["dq"], noise["ddq"]))


@functools.cache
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
    lists where the schema wants a flat list of numbers (OmegaConf lets ``key=[[1,2]]`` through). A
    plug-in group's node is checked against the schema it carries (a shipped option's group schema); a
    ``_target_`` node's keys are its class's to judge (:func:`instantiate`)."""
    hints, known = _fields(schema)
    for key in cfg.keys():
        if key not in known:
            raise ConfigError(f"unknown config key {prefix}{key} (known in {prefix.rstrip('.') or 'the run config'}: "
                              f"{', '.join(sorted(known))})")
        hint = hints[key]
        if hint is typing.Any or dataclasses.is_dataclass(hint) or _is_number_list(hint):  # else nothing to look at
            node = cfg[key]
            sub = OmegaConf.get_type(node) if hint is typing.Any and isinstance(node, DictConfig) else hint
            if dataclasses.is_dataclass(sub):
                check_keys(node, sub, f"{prefix}{key}.")
            elif _is_number_list(hint) and node is not None:
                values = list(node)
                if any(not isinstance(v, (int, float)) or isinstance(v, bool) for v in values):
                    raise ConfigError(f"{prefix}{key} must be a flat list of numbers, got {_plain(node)}")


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


def _loops(cfg, grid: TimeGrid, plant, feedforward: bool = True, step_limit=loop_step_limit) -> dict:
    """Check every value that needs the plant but not the learner and build the run's loops on ``plant``: the
    nominal and true closed loops, the scenario and the warnings (``feedforward=False`` leaves out the gravity
    feed-forward, which only running needs; ``step_limit(loop)`` gives the RK4 limit)."""
    n = plant.n_joints
    check_memory(run_estimate(STREAMED_TRIALS, grid.n_samples, n), budget_bytes(cfg.sim.memory_budget_gb),
                 f"a run streaming trials of {grid.n_samples} samples × {n} joints", "raise sim.dt or shorten sim.T")
    if len(cfg.scenario.delta) not in (1, n):
        raise ConfigError(f"scenario.delta must have 1 or {n} entries, got {list(cfg.scenario.delta)}")
    reference, ignored_keys = build_reference(cfg.reference, n, grid.T)
    feedback = build_feedback(cfg.feedback, n, plant=plant, q_start=reference.sample(np.zeros(1))[0][0])
    scenario = build_scenario(cfg.scenario, n)
    gravity = None
    if feedforward and cfg.feedback.get("gravity_compensation", False):  # the controller's model of gravity: the nominal plant's
        gravity = np.stack([plant.gravity(q) for q in reference.sample(grid.t)[0]])
    nominal = ClosedLoop(plant, feedback, reference, grid, q_bound=cfg.sim.q_bound, feedforward=gravity)
    loop = ClosedLoop(plant.scaled(scenario.plant_factors), feedback, reference, grid, q_bound=cfg.sim.q_bound,
                      feedforward=gravity)
    check_reference_angles(cfg.reference, reference, grid, cfg.sim.q_bound)  # after ClosedLoop has checked sim.q_bound
    check_step(loop, step_limit(loop))
    return {"nominal": nominal, "loop": loop, "scenario": scenario, "warnings": (ignored_keys,) if ignored_keys else ()}


def _learner(cfg, nominal: ClosedLoop) -> tuple[Learner, tuple]:
    """The learner of ``cfg`` on the ``nominal`` loop and its warnings (keys its kind ignores, eq. 9 not holding)."""
    learner, ignored = build_learner(cfg.learner, nominal)
    notes = [ignored] if ignored else []
    residual = getattr(learner, "eq9_residual", np.zeros(1))
    if np.any(np.abs(residual) > 1e-9):
        notes.append(f"learner {cfg.learner.name!r}: eq. 9 does not hold, sum(A) - 1 = {residual.tolist()} "
                     "(the law then has no integral action on the input)")
    return learner, tuple(notes)


def _checked_loops(cfg, grid: TimeGrid) -> dict:
    """:func:`_loops` on the config's plant, with the reports of the nominal loop that a run writes: the
    feasibility of the reference under ``plant.u_max`` (:func:`flexilc.analysis.feasibility.feasibility`) and
    the check of the feedback alone (:func:`flexilc.analysis.feedback_check.feedback_check`), whose warning
    lines join the warnings when the reference needs more torque than the limits give or the feedback does not
    hold the arm on the reference (the latter is the report's ``warning``; it joins them unless the predicted
    trial 1 leaves the admissible set, which the run and the analysis then report as a divergence in trial 1)."""
    loops = _loops(cfg, grid, build_plant(cfg.plant))
    report = feasibility(loops["nominal"])  # the torque the reference needs against plant.u_max, before any trial
    check = feedback_check(loops["nominal"])  # the feedback alone holds the nominal arm on the reference
    check["warning"] = feedback_warning(check, feedback_text(cfg.feedback))
    shown = check["warning"] if check["trial1"]["diverged_t"] is None else None  # else trial 1's divergence says it
    notes = tuple(note for note in (feasibility_warning(report), shown) if note)
    return dict(loops, checks=notes, feasibility=report, feedback_check=check)


class BuildCache:
    """What :func:`build_run` builds from the part of a config that is neither the learner, the seed, the
    trial count nor the outputs, kept for the ``size`` configs built most recently: the plant, the loops and
    the reports of :func:`_checked_loops` (about 60 ms of a build on the paper's arm), so that the jobs of a
    sweep over seeds or learner gains build in a few ms each.

    One cache serves one session (a sweep, a batch, a benchmark): a plant or reference read from a file is
    taken as it was when first built. The learner is built afresh every time (a learner may keep state
    between trials), and so is everything the config's values are checked by that the cache does not
    cover (keys, ``trials``, ``seed``).
    """

    #: The config groups the cached part is built from.
    GROUPS = ("plant", "feedback", "reference", "scenario", "sim")

    def __init__(self, size: int = 16):
        self.size = size
        self._entries: OrderedDict[str, dict] = OrderedDict()

    def loops(self, cfg, grid: TimeGrid) -> dict:
        """:func:`_checked_loops` of ``cfg``, built or kept; the reports are copies the caller may change."""
        key = repr([_plain(cfg[group]) for group in self.GROUPS])
        if key in self._entries:
            self._entries.move_to_end(key)
        else:
            self._entries[key] = _checked_loops(cfg, grid)
            while len(self._entries) > self.size:
                self._entries.popitem(last=False)
        entry = self._entries[key]
        return dict(entry, feasibility=copy.deepcopy(entry["feasibility"]),
                    feedback_check=copy.deepcopy(entry["feedback_check"]))


def build_run(cfg, cache: BuildCache | None = None) -> dict:
    """Build and check everything in a composed run config: the fields of a
    :class:`flexilc.experiment.experiment.Experiment` (``Experiment.from_config`` assembles them), as a dict;
    among them the reports of the nominal loop (``feasibility``, ``feedback_check``, :func:`_checked_loops`),
    whose warnings join those of the build. ``cache``: a :class:`BuildCache` kept across the builds of a
    session, for the part of the config that is not the learner's, the seed or the trial count."""
    grid = _checked_grid(cfg)
    loops = _checked_loops(cfg, grid) if cache is None else cache.loops(cfg, grid)
    learner, notes = _learner(cfg, loops["nominal"])
    return dict(nominal=loops["nominal"], loop=loops["loop"], learner=learner, scenario=loops["scenario"],
                warnings=loops["warnings"] + notes + loops["checks"], feasibility=loops["feasibility"],
                feedback_check=loops["feedback_check"], trials=int(cfg.trials), seed=int(cfg.seed), keys=run_keys(cfg),
                config=cfg, memory_budget_gb=cfg.sim.memory_budget_gb)


def check_run(cfg, cache: dict) -> tuple[int, int]:
    """Every check of :func:`build_run`, cheaply, for the jobs of a sweep before the first one starts; returns the
    run's samples per trial and joints.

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
    _learner(cfg, _loops(cfg, grid, cache[plant_key], feedforward=False, step_limit=step_limit)["nominal"])
    return grid.n_samples, cache[plant_key].n_joints

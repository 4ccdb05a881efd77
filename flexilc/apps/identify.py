"""Identify the plant's parameters from measured trials: what ``flexilc identify`` does.

The arm ran one or more trials on the configured closed loop (its feedback, the reference, the grid)
with logged learning inputs v_r; :func:`identify` finds the plant parameters θ (``identify.params``:
stiffnesses K, rotor inertias J, friction F1, Fm, masses on request) whose simulated trials best match
the measured ones, by nonlinear least squares (``scipy.optimize.least_squares``, trust-region
reflective, with the physical bounds K, J, m > 0 and F1, Fm ≥ 0):

.. math::

    \\min_{\\theta, \\delta} \\tfrac12 \\sum_r \\sum_s \\sum_j
        \\big\\| (y_s^{\\rm sim}(t_j; \\theta, \\delta_r, v_r) - y_s^{\\rm meas}(t_j)) / \\sigma_s \\big\\|^2,

over the fitted signals s (``identify.signals``: q, and dq, ddq, u where the log has them measured),
each divided by its noise level σ_s. A real arm never starts exactly at q_d(0): each trial's start
offset δ_r (rad per joint; the links at q_d(0) + δ_r, at rest under gravity) is estimated alongside
(``identify.offsets``), so that its error does not bias θ.

The Jacobian is by forward differences of the compiled trial (one simulation per column and trial;
a start offset's column needs only its own trial's): :mod:`flexilc.sim.ltv` linearises the trial map
in the state and the input v, not in the plant's parameters, and a parameter's sensitivity would need
new compiled kernels, while a trial of the paper's arm costs about 4 ms (the UR5's 75 ms).

At the optimum the covariance of the estimates is σ̂² (JᵀJ)⁻¹ with σ̂² = ‖r‖² / (m − P) (m residuals,
P unknowns), so the standard errors take the noise level from the fit, not from ``identify.signals``.
Parameters the data cannot tell apart are refused before the fit, on the nominal model started exactly at
q_d(0) (so that what is judged is the excitation the reference and the logged v command, not the transient of
a noisy start), and again at the estimates: the Jacobian with each column scaled to unit norm must have
full rank and a condition number within ``identify.max_condition``
(a column of zeros: a parameter the motion does not excite; a large condition number: a combination of
parameters that changes the signals as little as the noise does); the message names the combination.

:func:`preset_text` writes the estimates as a plant preset: the plant's own keys (those of its YAML in
conf/plant/), the estimated entries replaced, and the intervals in a comment block.
"""

from __future__ import annotations

import dataclasses
import re
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml
from scipy.optimize import least_squares

from flexilc.config.options import PLANTS, PlantOption
from flexilc.errors import ConfigError
from flexilc.io.atomic import atomic_path
from flexilc.io.measured import MeasuredTrial, read_log
from flexilc.sim import ClosedLoop

#: Per-joint parameters of every elastic-joint plant: field -> (unit, strictly positive).
JOINT_FIELDS = {"K": ("N·m/rad", True), "J": ("kg·m²", True), "F1": ("N·m·s/rad", False), "Fm": ("N·m·s/rad", False)}
#: The signals a fit can use and their units.
SIGNALS = {"q": "rad", "dq": "rad/s", "ddq": "rad/s²", "u": "N·m"}
_SELECTOR = re.compile(r"(K|J|F1|Fm|m)_?(\d*)")
_STEP = 1e-7  # forward-difference step, relative to each unknown's scale


@dataclass(frozen=True)
class Parameter:
    """One estimated plant entry.

    ``name`` is how it is printed (``K_2``: the stiffness of joint 2; ``m_2``: the mass of body 2), ``field``
    the plant's attribute (``K``, ``m2`` for the two-link arm's tip mass, ``mass`` for a chain's bodies),
    ``index`` the 0-based joint of a per-joint field (None for a scalar field), ``unit`` its unit,
    ``positive`` whether it must be > 0 (else ≥ 0).
    """

    name: str
    field: str
    index: int | None
    unit: str
    positive: bool


def parameters(plant, selectors: list[str]) -> list[Parameter]:
    """The plant entries ``selectors`` name, in order, each once.

    A selector is ``K``, ``J``, ``F1``, ``Fm`` (every joint) or one of them with a joint number from 1
    (``K2``, ``K_2``, ``F1_2``), or ``m`` / ``m<i>``: the masses of the two-link arm (``m1``, ``m2``, kg)
    or a chain's body masses (a body's inertia scaled with it, as ``scenario.plant_factors`` does).

    Raises
    ------
    ConfigError
        A selector that names no parameter of this plant (one line, with what it has).
    """
    n = plant.n_joints
    known = "K, J, F1, Fm, m, each alone or with a joint number (K2, F1_2)"
    if not selectors:
        raise ConfigError(f"identify.params is empty: name what to estimate ({known})")
    out: list[Parameter] = []
    for sel in selectors:
        match = _SELECTOR.fullmatch(str(sel))
        if match is None:
            raise ConfigError(f"identify.params: {sel!r} is not a parameter of the plant (known: {known})")
        key, num = match.group(1), match.group(2)
        idx = [int(num) - 1] if num else list(range(n))
        if any(not 0 <= i < n for i in idx):
            raise ConfigError(f"identify.params: {sel!r}: the plant has joints 1 … {n}")
        for i in idx:
            p = _parameter(plant, key, i, sel)
            if p not in out:
                out.append(p)
    return out


def _parameter(plant, key: str, i: int, sel: str) -> Parameter:
    """The entry ``key`` of joint (or body) ``i`` (0-based) of ``plant``; ``sel`` names it in the error."""
    if key in JOINT_FIELDS:
        if not isinstance(getattr(plant, key, None), tuple):
            raise ConfigError(f"identify.params: {sel!r}: the plant {type(plant).__name__} has no per-joint {key}")
        unit, positive = JOINT_FIELDS[key]
        return Parameter(f"{key}_{i + 1}", key, i, unit, positive)
    if isinstance(getattr(plant, "mass", None), np.ndarray):
        return Parameter(f"m_{i + 1}", "mass", i, "kg", True)
    if isinstance(getattr(plant, f"m{i + 1}", None), float):
        return Parameter(f"m_{i + 1}", f"m{i + 1}", None, "kg", True)
    raise ConfigError(f"identify.params: {sel!r}: the plant {type(plant).__name__} has no masses to estimate")


def value(plant, p: Parameter) -> float:
    """The current value of ``p`` in ``plant``."""
    v = getattr(plant, p.field)
    return float(v if p.index is None else v[p.index])


def with_values(plant, params: list[Parameter], theta: np.ndarray):
    """A copy of ``plant`` with ``params`` set to ``theta`` (a chain's body inertia scaled with its mass)."""
    changes: dict = {}
    for p, x in zip(params, theta, strict=True):
        if p.field == "mass":
            mass = np.array(changes.get("mass", plant.mass), dtype=float)
            inertia = np.array(changes.get("inertia", plant.inertia), dtype=float)
            inertia[p.index] *= x / mass[p.index]
            mass[p.index] = x
            changes.update(mass=mass, inertia=inertia)
        elif p.index is None:
            changes[p.field] = float(x)
        else:
            entries = list(changes.get(p.field, getattr(plant, p.field)))
            entries[p.index] = float(x)
            changes[p.field] = tuple(entries)
    return dataclasses.replace(plant, **changes)


def _scales(plant, params: list[Parameter], theta0: np.ndarray) -> np.ndarray:
    """A typical size of each parameter: its start value, or for a friction starting at 0 one hundredth of
    the joint's critical rotor damping √(K J) (N·m·s/rad)."""
    scale = np.abs(theta0).astype(float)
    for c, p in enumerate(params):
        if scale[c] == 0.0:
            scale[c] = 0.01 * np.sqrt(plant.K[p.index] * plant.J[p.index]) if p.index is not None else 1.0
    return scale


@dataclass(frozen=True)
class Estimate:
    """What :func:`identify` found.

    Attributes
    ----------
    params : tuple of Parameter
    start, theta, se : ndarray, shape (p,)
        The starting values (the configured plant's), the estimates and their standard errors, in each
        parameter's unit.
    offsets, offsets_se : ndarray, shape (R, n)
        Each trial's estimated start offset δ_r and its standard error, rad (zeros when not estimated).
    rms : dict
        Signal -> RMS of its residual at the optimum (in the signal's unit).
    condition : float
        Condition number of the Jacobian at the optimum, each column scaled to unit norm.
    residuals : int
        Number of residuals m.
    nfev, njev : int
        Residual and Jacobian evaluations (each a simulation of every trial; a Jacobian P of them).
    wall_s : float
        Wall time of the fit, s.
    plant : object
        The configured plant with the estimates.
    """

    params: tuple
    start: np.ndarray
    theta: np.ndarray
    se: np.ndarray
    offsets: np.ndarray
    offsets_se: np.ndarray
    rms: dict
    condition: float
    residuals: int
    nfev: int
    njev: int
    wall_s: float
    plant: object

    def relative_interval(self) -> np.ndarray:
        """Half-width of each ±2σ interval over |estimate| (inf for an estimate at 0)."""
        with np.errstate(divide="ignore"):
            return np.where(self.theta != 0, 2 * self.se / np.abs(self.theta), np.inf)


class _Fit:
    """The residuals and their forward-difference Jacobian over the unknowns z = (θ, δ_1 … δ_R)."""

    def __init__(self, loop: ClosedLoop, trials: list[MeasuredTrial], params: list[Parameter], signals: dict,
                 offsets: bool):
        self.loop, self.trials, self.params, self.offsets = loop, trials, params, offsets
        self.signals = signals
        self.qd0 = loop.reference.sample(np.zeros(1))[0][0]
        self.n = loop.n_joints
        self.measured = [{s: getattr(tr, s) for s in signals} for tr in trials]
        self.cache: tuple | None = None

    def split(self, z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """θ (p,) and the start offsets δ (R, n), rad (zeros when not estimated), of the unknowns z."""
        p = len(self.params)
        delta = z[p:].reshape(len(self.trials), self.n) if self.offsets else np.zeros((len(self.trials), self.n))
        return z[:p], delta

    def trial_residual(self, loop: ClosedLoop, r: int, delta: np.ndarray) -> np.ndarray:
        """Trial r's weighted residuals on ``loop`` started at q_d(0) + ``delta``, flat."""
        n = self.n
        res = loop.simulate(loop.plant.rest_state(self.qd0 + delta), self.trials[r].v)
        x, ddq, u = res.x, res.ddq, res.u
        if not res.ok:  # a diverged model trial: its samples from there on as far off as the bound
            x, ddq, u = x.copy(), ddq.copy(), u.copy()
            x[res.bad_sample:], ddq[res.bad_sample:], u[res.bad_sample:] = loop.q_bound, 0.0, 0.0
        sim = {"q": x[:, :n], "dq": x[:, n:2 * n], "ddq": ddq, "u": u}
        return np.concatenate([((sim[s] - self.measured[r][s]) / sd).ravel() for s, sd in self.signals.items()])

    def loop_at(self, theta: np.ndarray) -> ClosedLoop:
        """The closed loop (its feedback and feed-forward as they ran) around the plant with ``theta``."""
        return dataclasses.replace(self.loop, plant=with_values(self.loop.plant, self.params, theta))

    def residual(self, z: np.ndarray) -> np.ndarray:
        """The weighted residuals at z, shape (R · S · N · n,): trial by trial, signal by signal; kept for
        :meth:`jacobian` at the same z."""
        theta, delta = self.split(z)
        loop = self.loop_at(theta)
        parts = [self.trial_residual(loop, r, delta[r]) for r in range(len(self.trials))]
        self.cache = (z.copy(), parts)
        return np.concatenate(parts)

    def jacobian(self, z: np.ndarray, scale: np.ndarray) -> np.ndarray:
        """∂r/∂z (m × P) by forward differences of step 1e-7 × ``scale`` (each unknown's typical size): a
        parameter's column simulates every trial, a start offset's only its own trial."""
        if self.cache is None or not np.array_equal(self.cache[0], z):
            self.residual(z)
        base = self.cache[1]
        sizes = np.cumsum([0, *(b.size for b in base)])
        theta, delta = self.split(z)
        p, R = len(self.params), len(self.trials)
        jac = np.zeros((sizes[-1], z.size))
        for c in range(p):
            step = _STEP * scale[c]
            th = theta.copy()
            th[c] += step
            loop = self.loop_at(th)
            for r in range(R):
                jac[sizes[r]:sizes[r + 1], c] = (self.trial_residual(loop, r, delta[r]) - base[r]) / step
        if self.offsets:
            loop = self.loop_at(theta)
            for r in range(R):
                for j in range(self.n):
                    c = p + r * self.n + j
                    d = delta[r].copy()
                    d[j] += _STEP * scale[c]
                    jac[sizes[r]:sizes[r + 1], c] = (self.trial_residual(loop, r, d) - base[r]) / (_STEP * scale[c])
        return jac

    def names(self) -> list[str]:
        """How errors name the unknowns: the parameters', then the start offsets'."""
        extra = [f"the start offset of trial {r + 1}, joint {j + 1}" for r in range(len(self.trials))
                 for j in range(self.n)] if self.offsets else []
        return [p.name for p in self.params] + extra


def covariance(jac: np.ndarray, r: np.ndarray) -> np.ndarray:
    """σ̂² (JᵀJ)⁻¹ (P × P) of least-squares estimates, with ``jac`` the residuals' Jacobian (m × P) at the
    optimum and σ̂² = ‖r‖² / (m − P) from the residuals ``r`` (m,) there; (JᵀJ)⁻¹ through the SVD of J with its
    columns scaled to unit norm (the parameters' units may differ by orders of magnitude)."""
    norms = np.linalg.norm(jac, axis=0)
    _, s, vt = np.linalg.svd(jac / norms, full_matrices=False)
    sigma2 = float(r @ r) / max(r.size - jac.shape[1], 1)
    return sigma2 * (vt.T / s**2) @ vt / np.outer(norms, norms)


#: A parameter whose change by its own size (100 %) moves the weighted residuals by less than this, RMS (in
#: units of the noise of ``identify.signals``), does not change the fitted signals: it is not identifiable.
DEAD = 1e-3


def check_identifiable(jac: np.ndarray, scale: np.ndarray, names: list[str], max_condition: float,
                       where: str) -> float:
    """The condition number of ``jac`` (m × P, the weighted residuals' Jacobian) with its columns scaled to
    unit norm; a ConfigError naming the parameters when a column barely moves the residuals (:data:`DEAD`, for a
    change of the parameter by ``scale``: the rank is short) or the condition number exceeds ``max_condition``
    (``where``: at the start values, at the estimates)."""
    norms = np.linalg.norm(jac, axis=0)
    dead = np.flatnonzero(~(norms * scale / np.sqrt(jac.shape[0]) >= DEAD))
    if dead.size:
        listed = ", ".join(names[i] for i in dead[:6]) + (" …" if dead.size > 6 else "")
        one = dead.size == 1
        raise ConfigError(f"identify: the data cannot identify {listed}: {'it does' if one else 'they do'} not change "
                          f"the fitted signals {where} (changed by {'its' if one else 'their'} own size, by less than "
                          f"{DEAD:g} of the noise; the Jacobian has rank {jac.shape[1] - dead.size} of {jac.shape[1]}); "
                          f"drop {'it' if one else 'them'} from identify.params or run a trial that moves "
                          f"{'it' if one else 'them'} (experiment=identify_excitation)")
    s, vt = np.linalg.svd(jac / norms, full_matrices=False)[1:]
    condition = float(s[0] / s[-1]) if s[-1] > 0 else np.inf
    if not condition <= max_condition:
        w = vt[-1] / np.abs(vt[-1]).max()
        involved = np.flatnonzero(np.abs(w) >= 0.2)
        w = w * np.sign(w[involved[0]])  # the direction's sign is arbitrary: the first named one positive
        combo = " ".join(f"{'+' if w[i] >= 0 else '−'} {abs(w[i]):.2f}·{names[i]}" for i in involved).lstrip("+ ")
        listed = ", ".join(names[i] for i in involved)
        raise ConfigError(f"identify: the data cannot tell apart {listed}: the Jacobian {where}, each column scaled to "
                          f"unit norm, has condition number {condition:.3g} (identify.max_condition = {max_condition:g}); "
                          f"the combination {combo} (columns scaled) barely changes the fitted signals; estimate fewer "
                          "of them (identify.params) or excite them apart")
    return condition


def check_signals(trials: list[MeasuredTrial], signals: dict, sources: list[str]) -> dict:
    """``identify.signals`` (signal -> noise standard deviation, > 0) checked against the logs: each fitted
    signal must be measured in every trial (not derived from q, not missing)."""
    if not signals:
        raise ConfigError("identify.signals is empty: name the signals to fit, e.g. {q: 1.0e-3} (rad)")
    out = {}
    for s, sd in signals.items():
        if s not in SIGNALS:
            raise ConfigError(f"identify.signals: unknown signal {s!r} (known: {', '.join(SIGNALS)})")
        if not (sd is not None and np.isfinite(sd) and sd > 0):
            raise ConfigError(f"identify.signals.{s} = {sd!r}: the noise standard deviation of {s}, > 0 ({SIGNALS[s]})")
        for tr, src in zip(trials, sources, strict=True):
            if s in tr.derived or not np.all(np.isfinite(getattr(tr, s))):
                raise ConfigError(f"identify.signals.{s}: {src} has no measured {s} (derived from q or not logged); "
                                  "fit only measured signals")
        out[s] = float(sd)
    return out


def identify(loop: ClosedLoop, trials: list[MeasuredTrial], params: list[str], signals: dict,
             offsets: bool = True, max_condition: float = 1e4, max_nfev: int = 50,
             sources: list[str] | None = None) -> Estimate:
    """Estimate ``params`` of ``loop``'s plant from measured ``trials`` run on ``loop``.

    Parameters
    ----------
    loop : ClosedLoop
        The closed loop the trials ran on: its plant is the starting point (the nominal model), its
        feedback, feed-forward, reference and grid are what the arm ran.
    trials : list of MeasuredTrial
        On the loop's grid (arrays (N, n)); each trial's own v is simulated.
    params : list of str
        Selectors of :func:`parameters` (``identify.params``).
    signals : dict
        Fitted signal -> its noise standard deviation (``identify.signals``; q in rad, dq rad/s, ddq rad/s²,
        u N·m): the weights of the residuals.
    offsets : bool
        Estimate each trial's start offset δ_r (n per trial).
    max_condition : float
        Refuse when the scaled Jacobian's condition number exceeds this (:func:`check_identifiable`).
    max_nfev : int
        Residual evaluations the solver may spend.
    sources : list of str, optional
        How the trials are named in errors (their files).

    Raises
    ------
    ConfigError
        Parameters the plant does not have, signals the logs do not measure, parameters the data cannot
        tell apart.
    """
    start_time = time.perf_counter()
    if not trials:
        raise ConfigError("identify: no measured trial (--data)")
    if not max_condition > 1:
        raise ConfigError(f"identify.max_condition = {max_condition!r}: a condition number > 1")
    if not max_nfev >= 1:
        raise ConfigError(f"identify.max_nfev = {max_nfev!r}: at least 1 evaluation")
    sources = sources or [f"trial {r + 1}" for r in range(len(trials))]
    chosen = parameters(loop.plant, list(params))
    signals = check_signals(trials, dict(signals), sources)
    fit = _Fit(loop, trials, chosen, signals, offsets)
    theta0 = np.array([value(loop.plant, p) for p in chosen])
    delta0 = np.stack([tr.q[0] - fit.qd0 for tr in trials]).ravel() if offsets else np.zeros(0)
    z0 = np.concatenate([theta0, delta0])
    typical = _scales(loop.plant, chosen, theta0)
    scale = np.concatenate([typical, np.full(delta0.size, 1e-3)])
    lower = np.concatenate([[1e-6 * s if p.positive else 0.0 for p, s in zip(chosen, typical, strict=True)],
                            np.full(delta0.size, -np.inf)])
    names = fit.names()
    at_rest_start = np.concatenate([theta0, np.zeros(delta0.size)])  # the motion the reference and v command
    check_identifiable(fit.jacobian(at_rest_start, scale), scale, names, max_condition, "at the start values")
    njev = 0

    def jac(z):
        nonlocal njev
        njev += 1
        return fit.jacobian(z, scale)

    sol = least_squares(fit.residual, z0, jac=jac, bounds=(lower, np.inf), x_scale=scale, method="trf",
                        max_nfev=max_nfev)
    J = fit.jacobian(sol.x, scale)
    condition = check_identifiable(J, scale, names, max_condition, "at the estimates")
    r = fit.residual(sol.x)
    se = np.sqrt(np.diag(covariance(J, r)))
    p = len(chosen)
    theta, delta = fit.split(sol.x)
    block = r.reshape(len(trials), len(signals), -1)  # per trial: each signal's N·n residuals in turn
    rms = {name: float(sd * np.sqrt(np.mean(block[:, i] ** 2))) for i, (name, sd) in enumerate(signals.items())}
    offsets_se = se[p:].reshape(len(trials), loop.n_joints) if offsets else np.zeros_like(delta)
    return Estimate(params=tuple(chosen), start=theta0, theta=theta, se=se[:p], offsets=delta, offsets_se=offsets_se,
                    rms=rms, condition=condition, residuals=int(r.size), nfev=int(sol.nfev), njev=njev + 1,
                    wall_s=time.perf_counter() - start_time, plant=with_values(loop.plant, chosen, theta))


# ------------------------------------------------------------------------------------------ the preset

def preset_keys(plant_node: dict) -> tuple:
    """The keys of the plant's own YAML for the composed ``plant_node``: ``model`` and its option's keys
    (:data:`flexilc.config.options.PLANTS`), the option's own before those every plant has; a plug-in's
    (``_target_``) keys as they are."""
    if plant_node.get("_target_"):
        return tuple(plant_node)
    option = PLANTS[plant_node["model"]]
    base = [f.name for f in dataclasses.fields(PlantOption)]
    own = [f.name for f in dataclasses.fields(option) if f.name not in base]
    return tuple(["model", *(k for k in own if k != "model"), *base])


def check_preset(plant_node: dict, params: list[Parameter]) -> tuple:
    """The preset's keys (:func:`preset_keys`) if they can hold every estimate, else a ConfigError naming the
    one they cannot (a URDF's masses come from its file): checked before the fit."""
    keys = preset_keys(plant_node)
    for p in params:
        key = "m" if p.field == "mass" else p.field
        if key not in keys:
            raise ConfigError(f"identify: the preset of plant.model={plant_node.get('model')} has no key {key!r} for "
                              f"{p.name} (its keys: {', '.join(keys)}); drop {p.name} from identify.params")
    return keys


def preset_node(plant_node: dict, estimate: Estimate) -> dict:
    """The plant preset's keys (:func:`check_preset`) from the composed ``plant_node``, with the estimated
    entries replaced (a list given as one number for every joint is written per joint; a chain's body
    inertia ``I`` scaled with its mass)."""
    node = {k: plant_node.get(k) for k in check_preset(plant_node, list(estimate.params))}
    n = len(estimate.plant.K)
    for p, x in zip(estimate.params, estimate.theta, strict=True):
        key = "m" if p.field == "mass" else p.field
        if p.index is None:
            node[key] = float(x)
            continue
        entries = _per_joint_list(node[key], estimate.plant.mass if key == "m" else getattr(estimate.plant, key), n)
        if key == "m" and node.get("I") is not None:
            inertia = _per_joint_list(node["I"], None, n)
            inertia[p.index] *= float(x) / entries[p.index]
            node["I"] = inertia
        entries[p.index] = float(x)
        node[key] = entries
    return node


def _per_joint_list(entries, fallback, n: int) -> list[float]:
    """A config list (one number for every joint, or n) as n floats; None takes ``fallback`` (the plant's own)."""
    values = list(fallback) if entries is None else [float(e) for e in entries]
    return values * n if len(values) == 1 else values


def usage(path: Path) -> str:
    """How runs pick the preset at ``path``: Hydra finds ``plant=<name>`` as ``<dir>/plant/<name>.yaml`` on
    its search path."""
    path = Path(path).resolve()
    if path.parent.name == "plant":
        return f"flexilc run plant={path.stem} 'hydra.searchpath=[file://{path.parent.parent}]' ..."
    return (f"move it to <dir>/plant/{path.name} and run flexilc run plant={path.stem} "
            "'hydra.searchpath=[file://<dir>]' ...")


def preset_text(node: dict, estimate: Estimate, sources: list[str], path: Path) -> str:
    """The YAML of the plant preset at ``path``: a comment block with how to use it (:func:`usage`), the
    estimates, their standard errors and ±2σ intervals and the fit, then the plant group's schema line (not for
    a plug-in) and ``node``'s keys."""
    name = Path(path).stem
    lines = [f"# Plant preset {name!r} written by `flexilc identify` from {len(sources)} measured trial"
             f"{'s' if len(sources) != 1 else ''}: {', '.join(sources)}.",
             f"# Use it as the nominal model (learn-step, analyze: the same): {usage(path)}",
             "# estimate ± standard error, [±2σ interval], (start value):"]
    for p, x, s, x0 in zip(estimate.params, estimate.theta, estimate.se, estimate.start, strict=True):
        lines.append(f"#   {p.name:<6} = {x:.6g} ± {s:.2g} {p.unit}  [{x - 2 * s:.6g}, {x + 2 * s:.6g}]  ({x0:g})")
    fit = ", ".join(f"{s} {v:.3g} {SIGNALS[s]}" for s, v in estimate.rms.items())
    lines.append(f"# fit residual RMS: {fit}; {estimate.residuals} residuals; condition number of the scaled "
                 f"Jacobian {estimate.condition:.3g}")
    body = "" if node.get("_target_") else yaml.safe_dump({"defaults": ["/schema/plant@_here_", "_self_"]},
                                                         sort_keys=False, default_flow_style=False)
    body += yaml.safe_dump(node, sort_keys=False, default_flow_style=None, allow_unicode=True)
    return "\n".join(lines) + "\n" + body


def write_preset(path: Path, text: str) -> None:
    """``text`` to ``path`` (.yaml), written whole or not at all."""
    path = Path(path)
    if path.suffix.lower() not in (".yaml", ".yml"):
        raise ConfigError(f"--out {path}: a plant preset is a .yaml file")
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(path) as tmp:
        tmp.write_text(text)


def report_lines(estimate: Estimate, flag: float) -> list[str]:
    """The estimates as printed: one line a parameter (estimate ± SE, the ±2σ interval, the start value; those
    whose ±2σ half-width exceeds ``flag`` of the estimate marked as poorly identified), then the fit."""
    out = []
    for p, x, s, x0, rel in zip(estimate.params, estimate.theta, estimate.se, estimate.start,
                                estimate.relative_interval(), strict=True):
        poor = "" if not rel > flag else ("  poorly identified (its ±2σ interval includes 0)" if 2 * s >= abs(x) else
                                          f"  poorly identified (±2σ is {100 * rel:.3g} % of it)")
        out.append(f"  {p.name:<6} = {x:<11.6g} ± {s:<8.2g} {p.unit:<10} [{x - 2 * s:.6g}, {x + 2 * s:.6g}]  "
                   f"(start {x0:g}){poor}")
    fit = ", ".join(f"{s} {v:.3g} {SIGNALS[s]}" for s, v in estimate.rms.items())
    out.append(f"  fit residual RMS: {fit} ({estimate.residuals} residuals); condition number of the scaled Jacobian "
               f"{estimate.condition:.3g}; {estimate.nfev} evaluations, {estimate.wall_s:.1f} s")
    return out


# ----------------------------------------------------------------------------------------- the edges

def split_data(data: list[Path] | None, args: list[str]) -> tuple[list[Path], list[str]]:
    """The logs and the overrides of ``flexilc identify``: ``--data`` may be repeated, and the files a shell
    glob puts after one ``--data`` (``--data trial_*.parquet``) arrive as arguments without ``=``; an
    argument that is neither an override nor an existing file is refused."""
    logs, overrides = [Path(d) for d in data or []], []
    for a in args:
        if "=" in a or a.startswith("~"):
            overrides.append(a)
        elif Path(a).exists():
            logs.append(Path(a))
        else:
            raise ConfigError(f"{a}: not an override (key=value) and no such file or bag")
    if not logs:
        raise ConfigError("identify needs at least one measured trial: --data FILE (.parquet, .csv or a ROS 2 bag)")
    return logs, overrides


def identify_logs(exp, data: list[Path], out: Path | None = None) -> tuple[Estimate, Path | None]:
    """``flexilc identify``: read the logs ``data`` with the checks of ``learn-step`` (:func:`flexilc.io.measured.read_log`:
    the config's grid and joints, ``measured.*``), estimate ``identify.params`` on ``exp``'s nominal closed loop
    (:func:`identify`, the ``identify.*`` config) and write the plant preset to ``out`` (.yaml), if given.
    Returns the estimate and the preset's path."""
    from omegaconf import OmegaConf

    from flexilc.apps.learn_step import joint_names

    cfg = exp.config
    measured = OmegaConf.to_container(cfg.measured, resolve=True)
    settings = OmegaConf.to_container(cfg.identify, resolve=True)
    plant_node = OmegaConf.to_container(cfg.plant, resolve=True)
    loop = exp.nominal
    if out is not None:
        if Path(out).suffix.lower() not in (".yaml", ".yml"):
            raise ConfigError(f"--out {out}: a plant preset is a .yaml file")
        check_preset(plant_node, parameters(loop.plant, settings["params"]))
    joints = joint_names(exp, measured) if any(Path(d).is_dir() for d in data) else None
    trials = [read_log(d, loop.grid, loop.n_joints, loop.q_bound, measured, joints) for d in data]
    if not settings["flag_interval"] > 0:
        raise ConfigError(f"identify.flag_interval = {settings['flag_interval']!r}: a fraction > 0 of the estimate")
    estimate = identify(loop, trials, settings["params"], settings["signals"], settings["offsets"],
                        settings["max_condition"], settings["max_nfev"], [str(d) for d in data])
    if out is not None:
        out = Path(out)
        write_preset(out, preset_text(preset_node(plant_node, estimate), estimate, [str(d) for d in data], out))
    return estimate, out

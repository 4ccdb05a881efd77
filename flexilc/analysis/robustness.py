"""Robustness map: how far the true plant may differ from the learner's nominal model.

At each point of a grid of plant-parameter factors the true plant is the nominal one with the
factors applied (:meth:`scaled`, as ``scenario.plant_factors`` makes it), under the same feedback
and feed-forward; the learner keeps its nominal model and gains. Each point is judged exactly as
``flexilc analyze`` judges the nominal plant, on the true plant's trial map linearised along its
own first trial (v = 0), never by simulating it:

* an eq. 7 law (:func:`flexilc.analysis.analyze.analyze`'s pieces): the spectral radius ρ of the
  lifted companion of M_i = 𝒬(A_i − B_i H_true), the monotonic bound (‖M_1‖₂ for first order, else
  the worst one-trial ratio of the predicted ‖e_q‖₂) and the predicted error norms;
* any other learner (:func:`flexilc.analysis.any_learner.predicted_errors`): the learner's own update,
  on its nominal model, run against the true plant's linearised trial map; the worst one-trial ratio
  of the predicted ‖e_q‖₂ is the monotonic bound.

The verdict is one of ``converges monotonically`` (bound < 1), ``converges asymptotically with
transient growth`` (ρ < 1, or the predicted norm falls over the K trials) or ``does not converge``,
and the predicted error ratio per trial is (‖e_q,K‖₂ / ‖e_q,1‖₂)^(1/(K−1)).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace

import numpy as np

from flexilc.analysis.analyze import linearised_first_trial, monotonic_bound, predicted_from, verdict
from flexilc.analysis.any_learner import predicted_errors
from flexilc.analysis.any_learner import verdict as any_verdict
from flexilc.analysis.convergence import spectral_radius
from flexilc.analysis.lifted import OneTrialMaps
from flexilc.analysis.result import worst_ratio
from flexilc.analysis.rk4_limit import loop_step_limit
from flexilc.analysis.steps import OnStep, Steps
from flexilc.errors import ConfigError, DivergenceError, LearnerError
from flexilc.learners import HigherOrderILC
from flexilc.sim import ClosedLoop

#: Short names of the verdicts, for the figure and the summary line.
SHORT = {"converges monotonically": "monotonic", "converges asymptotically with transient growth": "asymptotic",
         "does not converge": "diverges"}


@dataclass(frozen=True)
class RobustnessGrid:
    """The plant-parameter factors a robustness map visits (``analyze.robustness`` in conf/analyze.yaml).

    Parameters
    ----------
    params : tuple of str
        Keys of :meth:`scaled` (``scenario.plant_factors``: ``K``, ``J``, ``m`` every link mass, ``m2``,
        ``F1``, …), each varied alone with the others nominal.
    factors : tuple of float
        Factors, > 0, applied to each of ``params``; the nominal plant (× 1) is always a point.
    pair : tuple of str
        Empty, or two keys whose factors are also varied together: every pair of ``factors`` (and 1).
    trials : int
        K, the predicted trials per point (≥ 2).
    """

    params: tuple = ("K", "J", "m")
    factors: tuple = (0.5, 0.7, 1.4, 2.0)
    pair: tuple = ()
    trials: int = 10

    def __post_init__(self):
        object.__setattr__(self, "params", tuple(str(p) for p in self.params))
        object.__setattr__(self, "pair", tuple(str(p) for p in self.pair))
        factors = np.asarray(self.factors, dtype=float)
        bad = factors[~(np.isfinite(factors) & (factors > 0))]
        if bad.size or factors.size == 0:
            raise ConfigError(f"analyze.robustness.factors must all be > 0 (× the nominal value), got {list(self.factors)}")
        object.__setattr__(self, "factors", tuple(sorted({1.0, *factors.tolist()})))
        if not self.params:
            raise ConfigError("analyze.robustness.params must name at least one plant parameter, got []")
        if len(self.pair) not in (0, 2) or len(set(self.pair)) != len(self.pair):
            raise ConfigError(f"analyze.robustness.pair must be empty or two different parameters, got {list(self.pair)}")
        if int(self.trials) != self.trials or self.trials < 2:
            raise ConfigError(f"analyze.robustness.trials must be an integer ≥ 2, got {self.trials}")

    def check(self, plant) -> None:
        """Refuse a key that ``plant`` cannot scale, before anything is computed (ConfigError, one line)."""
        for key in dict.fromkeys(self.params + self.pair):
            try:
                plant.scaled({key: 1.0})
            except ConfigError as exc:
                raise ConfigError(f"analyze.robustness: {str(exc).partition(': ')[2]}") from None

    def points(self) -> list[dict]:
        """The factor sets, nominal ``{}`` first, then each parameter alone, then the pair's grid."""
        off = [f for f in self.factors if f != 1.0]
        points = [{}] + [{p: f} for p in self.params for f in off]
        if self.pair:  # every pair of factors, × 1 included, each point once
            a, b = self.pair
            pairs = ({k: f for k, f in ((a, fa), (b, fb)) if f != 1.0} for fa in self.factors for fb in self.factors)
            points += [p for p in pairs if p not in points]
        return points


def true_loop(nominal: ClosedLoop, factors: dict) -> ClosedLoop:
    """The nominal closed loop on the plant with ``factors`` applied (same feedback, reference, grid and
    feed-forward), as :func:`flexilc.config.build.build_run` makes a scenario's true loop."""
    return replace(nominal, plant=nominal.plant.scaled(factors)) if factors else nominal


def evaluate_point(loop: ClosedLoop, learner, trials: int) -> dict:
    """The verdict of ``learner`` (with its nominal model) on the true closed loop ``loop``, linearised.

    Returns
    -------
    dict
        ``verdict``, ``spectral_radius`` (eq. 7 only, else None), ``monotonic_bound``, ``predicted_norm_e_q``
        (K,) rad, ``max_abs_e_q_last`` (the worst joint's max|e_q| at trial K, rad), ``ratio_per_trial``;
        a point whose first trial or learning leaves the admissible set: ``does not converge`` and ``note`` (why,
        and whether ``sim.dt`` is beyond the plant's RK4 stability limit, :mod:`flexilc.analysis.rk4_limit`).
    """
    try:
        if isinstance(learner, HigherOrderILC):
            first, model = linearised_first_trial(loop, learner)
            maps = OneTrialMaps(learner, model)
            rho = spectral_radius(maps)["value"]
            predicted = predicted_from(loop, learner, first, model, trials)
            bound = monotonic_bound(maps, predicted["norm_e_q"])["value"]
            label = verdict(rho, bound, learner.order, predicted["norm_e_q"])[0]
        else:
            rho = None
            predicted = predicted_errors(loop, learner, trials)
            bound = worst_ratio(predicted["norm_e_q"], "")["value"]
            label = any_verdict(predicted["norm_e_q"], bound)[0]
    except (DivergenceError, LearnerError) as exc:
        note, (largest, _) = str(exc), loop_step_limit(loop)
        if loop.grid.dt > largest:  # the simulation's own instability, not the arm's
            note += f" (sim.dt = {loop.grid.dt:g} s is beyond this plant's RK4 stability limit, {largest:.3g} s)"
        return {"verdict": "does not converge", "spectral_radius": None, "monotonic_bound": None,
                "predicted_norm_e_q": [], "max_abs_e_q_last": None, "ratio_per_trial": None, "note": note}
    norms = predicted["norm_e_q"]
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        ratio = float((norms[-1] / norms[0]) ** (1.0 / (len(norms) - 1)))
    return {"verdict": label, "spectral_radius": rho, "monotonic_bound": bound, "predicted_norm_e_q": norms.tolist(),
            "max_abs_e_q_last": float(predicted["max_abs_e_q"][-1].max()), "ratio_per_trial": ratio}


def along(points: list[dict], param: str) -> list[tuple[float, dict]]:
    """The points with ``param`` alone scaled, and the nominal one, as (factor, point) in increasing factor."""
    chosen = [p for p in points if list(p["factors"]) in ([param], [])]
    return sorted(((p["factors"].get(param, 1.0), p) for p in chosen), key=lambda fp: fp[0])


def verdict_range(points: list[dict], param: str) -> list[float]:
    """[lowest, highest] factor of ``param`` around × 1 whose points (``param`` alone) share the nominal verdict."""
    line = along(points, param)
    factors, verdicts = [f for f, _ in line], [p["verdict"] for _, p in line]
    lo = hi = factors.index(1.0)
    while lo > 0 and verdicts[lo - 1] == verdicts[lo]:
        lo -= 1
    while hi < len(line) - 1 and verdicts[hi + 1] == verdicts[hi]:
        hi += 1
    return [factors[lo], factors[hi]]


def summary_line(learner: str, grid: RobustnessGrid, points: list[dict], ranges: dict) -> str:
    """``norm_optimal converges monotonically for K in [×0.5, ×2], J in […] (…)``: the nominal verdict and,
    per parameter, the factors around × 1 that keep it."""
    parts = ", ".join(f"{p} in [×{lo:.3g}, ×{hi:.3g}]" for p, (lo, hi) in ranges.items())
    return (f"{learner} {points[0]['verdict']} for {parts} (linearised; grid ×{grid.factors[0]:.3g}–"
            f"×{grid.factors[-1]:.3g}, {grid.trials} predicted trials)")


def robustness_map(experiment, grid: RobustnessGrid, on_step: OnStep | None = None) -> dict:
    """The robustness map of ``experiment``'s learner (a :class:`flexilc.Experiment`) over ``grid``.

    ``on_step(done, total, label)`` is called as each point starts (:mod:`flexilc.analysis.steps`).

    Returns
    -------
    dict
        ``analysis.json``'s ``robustness``: ``learner``, the grid (``params``, ``factors``, ``pair``, ``trials``),
        ``points`` (each ``factors`` and :func:`evaluate_point`'s fields), ``ranges`` (parameter ->
        :func:`verdict_range`), ``summary`` (:func:`summary_line`), ``method``, ``time_s`` (wall) and ``cpu_s``
        (this process's CPU time, s).
    """
    t0, c0 = time.perf_counter(), time.process_time()
    grid.check(experiment.nominal.plant)
    factor_sets = grid.points()
    steps = Steps(len(factor_sets), on_step)
    learner, points = experiment.learner, []
    for factors in factor_sets:
        steps("robustness map: " + (", ".join(f"{k} ×{f:.3g}" for k, f in factors.items()) or "nominal"))
        point = evaluate_point(true_loop(experiment.nominal, factors), learner, grid.trials)
        points.append({"factors": factors, **point})
    ranges = {p: verdict_range(points, p) for p in grid.params}
    name = experiment.keys["learner"]
    return {"learner": name, "params": list(grid.params), "factors": list(grid.factors), "pair": list(grid.pair),
            "trials": grid.trials,
            "method": "each point: the true plant (nominal × factors) linearised along its first trial (v = 0), the "
                      "learner with its nominal model; verdict as for the nominal plant, ratio per trial = "
                      "(‖e_q,K‖₂ / ‖e_q,1‖₂)^(1/(K−1)) of the predicted norms",
            "points": points, "ranges": ranges, "summary": summary_line(name, grid, points, ranges),
            "time_s": round(time.perf_counter() - t0, 3), "cpu_s": round(time.process_time() - c0, 3)}

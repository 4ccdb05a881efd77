"""``flexilc analyze``: will this learner converge on this plant, and why.

Puts together the paper's condition (eq. 8/9), the lifted analysis along the first
trial of the nominal plant, the frequency map at chosen configurations, and the error
norms that 30 (``trials``) nonlinear trials give, into one verdict.
"""

from __future__ import annotations

import time

import numpy as np

from flexilc.analysis.convergence import one_trial_norm, predict_errors, spectral_radius
from flexilc.analysis.eq8 import eq8_sums
from flexilc.analysis.frequency import frequency_map, reference_energy_band
from flexilc.analysis.lifted import LTVLifted, OneTrialMaps, lifted_model
from flexilc.analysis.result import AnalysisResult, worst_ratio
from flexilc.analysis.steps import OnStep, Steps
from flexilc.errors import DivergenceError
from flexilc.learners import HigherOrderILC
from flexilc.run.driver import run_trials, trial_errors
from flexilc.run.scenario import Scenario
from flexilc.sim.trial import TrialResult

#: A spectral radius within this of 1 is reported as 1 (no asymptotic contraction).
RHO_TOL = 1e-9


def default_configurations(experiment) -> dict[str, np.ndarray]:
    """Start, middle and end of the reference, rad."""
    loop = experiment.nominal
    t = np.array([0.0, 0.5 * loop.reference.t_end, loop.grid.T])
    qd = loop.reference.sample(t)[0]
    return {"start": qd[0], "middle": qd[1], "end": qd[2]}


def linearised_first_trial(loop, learner: HigherOrderILC) -> tuple[TrialResult, LTVLifted]:
    """The first trial of ``loop`` (v = 0, exact initial state) and the learner's lifted channel along it;
    a trial that leaves the admissible set is a :class:`DivergenceError` of trial 1."""
    N, n = loop.grid.n_samples, loop.n_joints
    x0, v0 = loop.initial_state(), np.zeros((N, n))
    first = loop.simulate(x0, v0)
    if not first.ok:
        raise DivergenceError(1, float(loop.grid.t[first.bad_sample]),
                              "the closed loop leaves the admissible set without learning input; "
                              "there is no trajectory to linearise along (is the feedback stabilising?)")
    return first, lifted_model(loop, learner, x0, v0)


def predicted_from(loop, learner: HigherOrderILC, first: TrialResult, model: LTVLifted, trials: int,
                   on_trial=None) -> dict:
    """The error norms of trials 1…K that the lifted ``model`` predicts from ``first``
    (:func:`~flexilc.analysis.convergence.predict_errors`)."""
    errors_1 = trial_errors(loop, first.x, first.ddq, loop.reference.sample(loop.grid.t))
    return predict_errors(learner, model, learner.learning_error(errors_1), errors_1[0], trials, on_trial=on_trial)


def monotonic_bound(maps: OneTrialMaps, predicted_norms: np.ndarray) -> dict:
    """‖M_1‖₂ for a first-order law, else the worst one-trial ratio of the predicted ‖e_q‖₂ (rad, (K,))."""
    if maps.learner.order == 1:
        return {"value": one_trial_norm(maps), "method": "‖M_1‖₂ = ‖Q(I − B·H)‖₂ of the lifted one-trial map "
                "(largest singular value, ARPACK)"}
    return worst_ratio(predicted_norms, "predicted by the lifted model (the one-step norm of a "
                       "block companion is ≥ 1 for any p > 1)")


def verdict(rho: float, bound: float, order: int, predicted_norms: np.ndarray, eq8: dict | None = None,
            bands: dict | None = None, omega_ref: float = 0.0) -> tuple[str, str]:
    """One of three verdicts and its reason; ``eq8`` and the frequency map's ``bands`` (below ``omega_ref``,
    rad/s) only add to the reason why it does not converge (the robustness map leaves them out)."""
    low_bands = {name: [b for b in bs if b[0] <= omega_ref] for name, bs in (bands or {}).items()}
    in_band = [f"{name}: {lo:.3g}–{hi:.3g} rad/s" for name, bs in low_bands.items() for lo, hi in bs]
    if rho >= 1.0 - RHO_TOL:
        reason = (f"spectral radius of the lifted trial map = {rho:.6f} ≥ 1, so the input error does not contract")
        if in_band:
            reason += (f"; the frequency factor is ≥ 1 inside the reference band (ω ≤ {omega_ref:.3g} rad/s): "
                       + "; ".join(in_band))
        if eq8 is not None and not eq8["holds"]:
            reason += f"; eq. 8 fails too (sum = {eq8['value']:.3g})"
        return "does not converge", reason
    if bound < 1.0:
        what = "‖M‖₂" if order == 1 else "the worst one-trial ratio of predicted error norms"
        return "converges monotonically", f"ρ = {rho:.4g} < 1 and {what} = {bound:.4g} < 1"
    if order == 1:
        why = f"‖M‖₂ = {bound:.4g} ≥ 1, so some input errors grow before they decay"
    else:
        k = int(np.argmax(predicted_norms[1:] / predicted_norms[:-1])) + 1
        why = (f"the predicted error norm grows from trial {k} to {k + 1} by {100 * (bound - 1):.3g} % "
               f"(worst one-trial ratio {bound:.4g} ≥ 1)")
    return "converges asymptotically with transient growth", f"ρ = {rho:.4g} < 1 but {why}"


def analyze(experiment, trials: int = 30, omega: np.ndarray | None = None,
            configurations: dict[str, np.ndarray] | None = None, on_step: OnStep | None = None) -> AnalysisResult:
    """Run every check on ``experiment`` (a :class:`flexilc.Experiment` with an eq. 7 learner).

    ``on_step(done, total, label)`` is called as each step starts (:mod:`flexilc.analysis.steps`):
    the linearisation, ρ, each simulated and each predicted trial, ‖M_1‖₂ (first order) and the
    frequency map at each configuration.
    """
    loop, learner = experiment.nominal, experiment.learner
    configurations = configurations or default_configurations(experiment)
    steps = Steps(2 + 2 * trials + (learner.order == 1) + len(configurations), on_step)
    timings = {}
    t0 = time.perf_counter()
    steps("linearising the first trial")
    eq8 = eq8_sums(loop, learner)

    # the linearisation trajectory: first trial of the nominal plant, v = 0, exact initial state
    t1 = time.perf_counter()
    first, model = linearised_first_trial(loop, learner)
    timings["lifted_jacobian_s"] = time.perf_counter() - t1
    maps = OneTrialMaps(learner, model)
    steps("spectral radius")
    t1 = time.perf_counter()
    rho = spectral_radius(maps)
    timings["spectral_radius_s"] = time.perf_counter() - t1

    # predicted (linear, lifted) against simulated (nonlinear) error norms, nominal plant
    simulated = run_trials(loop, learner, Scenario(name="nominal"), trials, seed=0,
                           on_trial=steps.trials("simulating", trials))
    predicted = predicted_from(loop, learner, first, model, trials, on_trial=steps.trials("predicting", trials))
    sim_norm = np.linalg.norm(simulated.errors[:, 0].reshape(simulated.n_trials, -1), axis=1)

    if learner.order == 1:
        steps("‖M_1‖₂")
    t1 = time.perf_counter()
    bound = monotonic_bound(maps, predicted["norm_e_q"])
    if learner.order == 1:
        timings["monotonic_bound_s"] = time.perf_counter() - t1

    if omega is None:
        omega = np.geomspace(0.05, np.pi / loop.grid.dt, 600)
    freq = {}
    for name, q_star in configurations.items():
        steps(f"frequency map at the {name} pose")
        freq.update(frequency_map(loop, learner, {name: q_star}, omega, trials))
    omega_ref = reference_energy_band(loop)
    bands = {name: c["bands"] for name, c in freq.items()}
    label, reason = verdict(rho["value"], bound["value"], learner.order, predicted["norm_e_q"], eq8, bands, omega_ref)
    timings["total_s"] = time.perf_counter() - t0

    sim_max = simulated.max_abs("e_q")
    K = simulated.n_trials
    track = np.abs(predicted["norm_e_q"][:K] - sim_norm) / np.maximum(sim_norm, 1e-300)
    return AnalysisResult(
        learner=experiment.keys["learner"], order=learner.order, verdict=label, reason=reason, eq8_sum=eq8,
        spectral_radius=rho, monotonic_bound=bound,
        frequency_map={
            "reference_band_rad_s": omega_ref,
            "configurations": {name: {k: v for k, v in c.items() if k != "factor"}
                               for name, c in freq.items()}},
        trials={
            "predicted_norm_e_q": predicted["norm_e_q"].tolist(),
            "simulated_norm_e_q": sim_norm.tolist(),
            "predicted_max_abs_e_q": predicted["max_abs_e_q"].tolist(),
            "simulated_max_abs_e_q": sim_max.tolist(),
            "simulated_status": simulated.status,
            "max_relative_gap": float(track.max()) if K else None},
        timings_s={k: round(v, 3) for k, v in timings.items()},
        omega=omega, factors={k: c["factor"] for k, c in freq.items()})

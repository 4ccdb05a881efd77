"""Convergence check for any learner through the :class:`~flexilc.learners.Learner` interface.

The eq. 7 analysis (lifted companion, spectral radius, frequency map) needs the law's A_i, B_i
and Q. A learner that is only a ``next_input`` (the model-based laws, a user's ``_target_``
class) is checked instead on the nominal trial map linearised along the first trial
(:func:`flexilc.analysis.lifted.nominal_trial_ltv`): the learner runs against that linear model, which
predicts e_k = e_1 − G v_k (e_dq from the model's state, e_ddq from its acceleration Jacobians); the
prediction is set beside the nonlinear simulation on the nominal plant, and the worst
one-trial ratio of predicted error norms is the monotonic bound. This says what the linearised,
nominal model predicts: neither the mismatched plant nor the noise of a scenario.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

from flexilc.analysis.lifted import nominal_trial_ltv
from flexilc.analysis.result import AnalysisResult, worst_ratio
from flexilc.analysis.steps import OnStep, Steps
from flexilc.learners import Learner
from flexilc.run.driver import run_trials, trial_errors
from flexilc.run.scenario import Scenario
from flexilc.sim import ClosedLoop

BOUND_HOW = "with the learner run against the nominal trial map linearised along trial 1 (v = 0)"


def predicted_errors(loop: ClosedLoop, learner: Learner, trials: int,
                     on_trial: Callable[[int], None] | None = None) -> dict:
    """Errors that ``loop``'s trial map linearised along its first trial (v = 0) predicts for trials 1…K
    under ``learner``, which keeps its own (nominal) model; ``on_trial(k)`` is called after each
    predicted trial k (1-based), for progress. ``loop`` is the nominal closed loop for the verdict, a
    mismatched one for the robustness map (:mod:`flexilc.analysis.robustness`).

    Returns
    -------
    dict
        ``norm_e_q`` (K,) the 2-norm over the trial and both joints, rad; ``max_abs_e_q`` (K, n), rad.
    """
    x0 = loop.initial_state()
    N, n = loop.grid.n_samples, loop.n_joints
    model = nominal_trial_ltv(loop, x0, np.zeros((N, n)))
    first = model.trajectory
    e1 = trial_errors(loop, first.x, first.ddq, loop.reference.sample(loop.grid.t))
    vs, es, norms, max_abs = [], [], [], []
    v = np.zeros((N, n))
    for k in range(1, trials + 1):
        dx = model.state_change(v)
        ddq = np.einsum("jab,jb->ja", model.ddq_x, dx) + np.einsum("jab,jb->ja", model.ddq_v, v)
        e = e1 - np.stack([dx[:, :n], dx[:, n:2 * n], ddq])
        norms.append(float(np.linalg.norm(e[0])))
        max_abs.append(np.abs(e[0]).max(axis=0))
        vs.insert(0, v)
        es.insert(0, e)
        del vs[learner.order:], es[learner.order:]
        if k < trials:  # the input after the last trial is never used
            v = learner.next_input(vs, es)
        if on_trial is not None:
            on_trial(k)
    return {"norm_e_q": np.array(norms), "max_abs_e_q": np.array(max_abs)}


def verdict(pred: np.ndarray, bound: float, model: str = "linearised nominal model") -> tuple[str, str]:
    """One of the three verdicts of :func:`flexilc.analysis.analyze.verdict` and its reason, from the predicted
    ‖e_q,k‖₂ (rad, (K,), K ≥ 2) and their worst one-trial ratio ``bound``; ``model`` names what predicted them.
    It does not converge when the norm ends no lower than it started or still grows at the last trial."""
    trials, ratios = len(pred), pred[1:] / pred[:-1]
    if not np.all(np.isfinite(pred)) or pred[-1] >= pred[0]:
        return "does not converge", f"the predicted error norm goes from {pred[0]:.4g} to {pred[-1]:.4g} rad in {trials} trials"
    if ratios[-1] >= 1.0:
        return "does not converge", (f"the predicted ‖e_q‖₂ still grows at the last trial ({trials - 1} to {trials}, ratio "
                                     f"{ratios[-1]:.4g} ≥ 1), from {pred[0]:.4g} to {pred[-1]:.4g} rad in {trials} trials")
    if bound < 1.0:
        return "converges monotonically", (
            f"every predicted trial lowers ‖e_q‖₂ (worst ratio {bound:.4g} < 1), from {pred[0]:.4g} to {pred[-1]:.3g} rad "
            f"in {trials} trials; {model}, not a proof for the nonlinear or mismatched plant")
    k = int(np.argmax(ratios)) + 1
    return "converges asymptotically with transient growth", (
        f"the predicted ‖e_q‖₂ falls from {pred[0]:.4g} to {pred[-1]:.3g} rad but grows from trial {k} to {k + 1} "
        f"(ratio {bound:.4g})")


def analyze_any(experiment, trials: int = 30, on_step: OnStep | None = None) -> AnalysisResult:
    """Predicted against simulated error norms and a verdict, for the learner of ``experiment`` (a
    :class:`flexilc.Experiment`); eq. 8, ρ and the frequency map are left empty: they are defined
    for eq. 7 only. ``on_step(done, total, label)`` is called as each predicted and each simulated
    trial starts (:mod:`flexilc.analysis.steps`)."""
    t0 = time.perf_counter()
    steps = Steps(2 * trials, on_step)
    predicted = predicted_errors(experiment.nominal, experiment.learner, trials,
                                 on_trial=steps.trials("predicting", trials))
    simulated = run_trials(experiment.nominal, experiment.learner, Scenario(name="nominal"), trials, seed=0,
                           on_trial=steps.trials("simulating", trials))
    sim_norm = np.linalg.norm(simulated.errors[:, 0].reshape(simulated.n_trials, -1), axis=1)
    pred = predicted["norm_e_q"]
    monotonic = worst_ratio(pred, BOUND_HOW)
    label, reason = verdict(pred, monotonic["value"])
    K = simulated.n_trials
    gap = np.abs(pred[:K] - sim_norm) / np.maximum(sim_norm, 1e-300)
    return AnalysisResult(
        learner=experiment.keys["learner"], order=experiment.learner.order, verdict=label, reason=reason,
        monotonic_bound=monotonic,
        trials={
            "predicted_norm_e_q": pred.tolist(), "simulated_norm_e_q": sim_norm.tolist(),
            "predicted_max_abs_e_q": predicted["max_abs_e_q"].tolist(),
            "simulated_max_abs_e_q": simulated.max_abs("e_q").tolist(),
            "simulated_status": simulated.status,
            "max_relative_gap": float(gap.max()) if K else None},
        timings_s={"total_s": round(time.perf_counter() - t0, 3)})

"""The one driver loop: simulate a trial, measure, let the learner compute the next input."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from flexilc.errors import LearnerError
from flexilc.history import History
from flexilc.learners import Learner
from flexilc.scenario import Scenario
from flexilc.sim import ClosedLoop


def measured_errors(ref, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray) -> np.ndarray:
    """(e_q, e_dq, e_ddq) = desired minus measured, shape (3, N, n), for q, dq, ddq of shape (N, n)
    and ``ref`` = (q_d, dq_d, ddq_d) on the same samples."""
    qd, dqd, ddqd = ref
    return np.stack([qd - q, dqd - dq, ddqd - ddq])


def trial_errors(loop: ClosedLoop, x: np.ndarray, ddq: np.ndarray, ref: tuple) -> np.ndarray:
    """(e_q, e_dq, e_ddq) = desired minus true, shape (3, N, n), for states x (N, 4n) and ddq (N, n)."""
    n = loop.n_joints
    return measured_errors(ref, x[:, :n], x[:, n:2 * n], ddq)


def run_trials(loop: ClosedLoop, learner: Learner, scenario: Scenario, trials: int, seed: int,
               on_trial: Callable[[int], None] | None = None) -> History:
    """Run ``trials`` learning trials on the (true) closed loop.

    Parameters
    ----------
    loop : ClosedLoop
        The true plant under feedback (for a scenario with plant mismatch, the mismatched plant).
    learner : Learner
        The learning law; it only sees past inputs and noisy measured errors.
    scenario : Scenario
        Initial error and measurement noise.
    trials : int
        Number of trials, ≥ 1; the first runs with v = 0.
    seed : int
        Seed of the measurement noise; the same seed gives the same run.
    on_trial : callable, optional
        Called as ``on_trial(k)`` after each finished trial k (1-based), for progress.

    Returns
    -------
    History
        The finished trials; on divergence, ``status == "diverged"`` and the diverged trial
        is reported but not kept. A :class:`~flexilc.errors.LearnerError` from the learner ends
        the run the same way, with the trial it could not compute and t = 0.
    """
    rng = np.random.default_rng(seed)
    grid = loop.grid
    ref = loop.reference.sample(grid.t)
    x0 = loop.initial_state(scenario.delta)
    N, n = grid.n_samples, loop.n_joints
    xs, ddqs, us, vs, es = [], [], [], [], []
    measured: list[np.ndarray] = []
    v = np.zeros((N, n))
    status = dict(status="complete")
    for k in range(1, trials + 1):
        result = loop.simulate(x0, v)
        if not result.ok:
            j = result.bad_sample
            q = result.x[j, :n]
            reason = ("non-finite state" if not np.all(np.isfinite(result.x[j])) or not np.all(np.isfinite(result.ddq[j]))
                      else f"|q| = {np.abs(q).max():.3g} rad beyond the bound {loop.q_bound:g} rad")
            status = dict(status="diverged", diverged_trial=k, diverged_t=float(grid.t[j]), diverged_reason=reason)
            break
        e = trial_errors(loop, result.x, result.ddq, ref)
        for store, value in ((xs, result.x), (ddqs, result.ddq), (us, result.u), (vs, v), (es, e)):
            store.append(value)
        measured.insert(0, scenario.measure(e, rng))
        if on_trial is not None:
            on_trial(k)
        if k < trials:
            try:
                v = learner.next_input(vs[::-1][: learner.order], measured[: learner.order])
            except LearnerError as exc:
                status = dict(status="diverged", diverged_trial=k + 1, diverged_t=0.0,
                              diverged_reason=f"the learner could not compute the input of trial {k + 1}: {exc}")
                break
        del measured[learner.order:]

    def stack(items, shape):
        return np.stack(items) if items else np.empty((0, *shape))

    return History(t=grid.t, x=stack(xs, (N, 4 * n)), ddq=stack(ddqs, (N, n)), u=stack(us, (N, n)),
                   v=stack(vs, (N, n)), errors=stack(es, (3, N, n)), reference=np.stack(ref), **status)

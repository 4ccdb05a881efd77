"""The one driver loop: simulate a trial, measure, let the learner compute the next input."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import replace

import numpy as np

from flexilc.errors import LearnerError
from flexilc.jit import njit_cached
from flexilc.learners import Learner
from flexilc.learners.limits import CLIP, clip_input, limit_rule
from flexilc.run.history import TRIAL_ARRAYS, History
from flexilc.run.outcome import INTERRUPTED, Outcome
from flexilc.run.scenario import Scenario
from flexilc.sim import ClosedLoop


def measured_errors(ref, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray) -> np.ndarray:
    """(e_q, e_dq, e_ddq) = desired minus measured, shape (3, N, n), for q, dq, ddq of shape (N, n)
    and ``ref`` = (q_d, dq_d, ddq_d) on the same samples."""
    qd, dqd, ddqd = ref
    return np.stack([qd - q, dqd - dq, ddqd - ddq])


@njit_cached()
def _state_errors(ref, x, ddq, out):  # pragma: no cover - compiled
    """``out`` (3, N, n) = ``ref`` (3, N, n) minus (q, dq) of the states ``x`` (N, 4n) and ``ddq`` (N, n)."""
    N, n = ddq.shape
    for k in range(N):
        for j in range(n):
            out[0, k, j] = ref[0, k, j] - x[k, j]
            out[1, k, j] = ref[1, k, j] - x[k, n + j]
            out[2, k, j] = ref[2, k, j] - ddq[k, j]


def trial_errors(loop: ClosedLoop, x: np.ndarray, ddq: np.ndarray, ref, out: np.ndarray | None = None) -> np.ndarray:
    """(e_q, e_dq, e_ddq) = desired minus true, shape (3, N, n), for states x (N, 4n) and ddq (N, n);
    ``ref`` = (q_d, dq_d, ddq_d) on the same samples (a tuple, or an array of shape (3, N, n)); written
    into ``out`` (3, N, n) when given. The same numbers as :func:`measured_errors` on x's q and dq."""
    N, n = np.shape(ddq)
    out = np.empty((3, N, n)) if out is None else out
    _state_errors(np.asarray(ref, dtype=np.float64), np.asarray(x, dtype=np.float64), np.asarray(ddq, dtype=np.float64), out)
    return out


def sample_reference(loop: ClosedLoop) -> np.ndarray:
    """(q_d, dq_d, ddq_d) of the loop's reference at its grid's samples, shape (3, N, n): rad, rad/s, rad/s²."""
    return np.stack(loop.reference.sample(loop.grid.t))


def iterate_trials(loop: ClosedLoop, learner: Learner, scenario: Scenario, trials: int, seed: int,
                   outcome: Outcome | None = None, should_stop: Callable[[], bool] | None = None,
                   reference: np.ndarray | None = None, out: History | None = None) -> Iterator[History]:
    """The one driver loop: run ``trials`` learning trials on the (true) closed loop, yielding each
    finished trial as a one-trial :class:`History` (``first_trial`` = its number). Only the learner's
    p past trials are kept, so memory does not grow with ``trials``.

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
    outcome : Outcome, optional
        Filled in with how the run ended: on divergence ``diverged`` with the trial and time (the
        diverged trial is not yielded); a :class:`~flexilc.errors.LearnerError` from the learner
        ends the run the same way, with the trial it could not compute and t = 0.
    should_stop : callable, optional
        Asked before each trial; when it returns True the run ends there as ``interrupted``
        (a SIGINT or SIGTERM, for instance).
    reference : ndarray, shape (3, N, n), optional
        The reference on the grid, :func:`sample_reference` (sampled here when not given); every
        yielded History carries it.
    out : History, optional
        A history with room for ``trials`` trials (:meth:`History.blank <flexilc.run.history.History.blank>`):
        trial k is written into its slot k − 1 and yielded as a view of it, so the whole run ends in one
        block without a copy (:func:`run_trials`). Without it each trial gets arrays of its own, which
        the caller may drop (memory does not grow with ``trials``).

    Notes
    -----
    Under torque limits (``loop.limited``) a learner whose rule is the clip (:func:`flexilc.learners.limits.limit_rule`)
    has its v_{k+1} clipped so that the commanded torque predicted from trial k, (u_k − v_k) + v_{k+1},
    stays within ±u_max (:func:`~flexilc.learners.limits.clip_input`); the clipped v is the one the
    next trial runs and the learner remembers (no wind-up). A learner's ``note`` after an update
    (a constrained update that fell back, say) goes into ``outcome.learner_notes`` with the trial.
    """
    outcome = Outcome() if outcome is None else outcome
    rng = np.random.default_rng(seed)
    grid = loop.grid
    t = grid.t
    reference = sample_reference(loop) if reference is None else reference
    x0 = loop.initial_state(scenario.delta)
    N, n = grid.n_samples, loop.n_joints
    inputs: list[np.ndarray] = []  # v_k, v_{k-1}, ... most recent first, at most p
    measured: list[np.ndarray] = []
    v = np.zeros((N, n))
    clip = loop.limited and limit_rule(learner) == CLIP
    for k in range(1, trials + 1):
        if should_stop is not None and should_stop():
            outcome.status = INTERRUPTED
            return
        block = History.blank(t, reference, 1) if out is None else out
        i = 0 if out is None else k - 1
        result = loop.simulate(x0, v, out=(block.x[i], block.ddq[i], block.u[i]))
        if not result.ok:
            j = result.bad_sample
            q = result.x[j, :n]
            reason = ("non-finite state" if not np.all(np.isfinite(result.x[j])) or not np.all(np.isfinite(result.ddq[j]))
                      else f"|q| = {np.abs(q).max():.3g} rad beyond the bound {loop.q_bound:g} rad")
            outcome.diverge(k, float(t[j]), reason)
            return
        e = trial_errors(loop, result.x, result.ddq, reference, out=block.errors[i])
        block.v[i] = v
        yield History(t=t, x=block.x[i:i + 1], ddq=block.ddq[i:i + 1], u=block.u[i:i + 1], v=block.v[i:i + 1],
                      errors=block.errors[i:i + 1], reference=reference, first_trial=k)
        inputs.insert(0, v)
        measured.insert(0, scenario.measure(e, rng))
        del inputs[learner.order:], measured[learner.order:]
        if k < trials:
            try:
                v_next = learner.next_input(inputs, measured)
            except LearnerError as exc:
                outcome.diverge(k + 1, 0.0, f"the learner could not compute the input of trial {k + 1}: {exc}")
                return
            if getattr(learner, "note", None):
                outcome.learner_notes.append(f"trial {k + 1}: {learner.note}")
            v = clip_input(v_next, result.u - v, loop.u_max) if clip else v_next


def blank_run(loop: ClosedLoop, trials: int) -> History:
    """A :meth:`History.blank <flexilc.run.history.History.blank>` with room for ``trials`` trials on ``loop``'s
    grid and reference (:func:`sample_reference`), for :func:`run_trials` to fill."""
    return History.blank(loop.grid.t, sample_reference(loop), trials)


def run_trials(loop: ClosedLoop, learner: Learner, scenario: Scenario, trials: int, seed: int,
               on_trial: Callable[[int], None] | None = None, should_stop: Callable[[], bool] | None = None,
               out: History | None = None) -> History:
    """All trials of :func:`iterate_trials` in one :class:`History` (memory grows with the trials).

    ``on_trial(k)`` is called after each finished trial k (1-based), for progress. The history's
    ``outcome`` says how the run ended (see :class:`~flexilc.run.outcome.Outcome`); on divergence the
    diverged trial is reported but not kept. ``out``: the :func:`blank_run` of ``loop`` and ``trials`` to
    fill, made by the caller (:class:`flexilc.experiment.batch.Batch` makes every run's in the calling thread,
    whose memory the runs one after another would reuse); made here when None.
    """
    out = blank_run(loop, trials) if out is None else out
    if out.n_trials != trials:
        raise ValueError(f"out has room for {out.n_trials} trials, not {trials}")
    outcome, reference = out.outcome, out.reference
    done = 0
    for trial in iterate_trials(loop, learner, scenario, trials, seed, outcome, should_stop, reference, out):
        done = trial.first_trial
        if on_trial is not None:
            on_trial(done)
    if done == trials:
        return out
    # diverged or interrupted: the finished trials in arrays of their own, so the rest of the block is freed
    return replace(out, **{name: getattr(out, name)[:done].copy() for name in TRIAL_ARRAYS})

"""How a run ended, in the one vocabulary every writer and reader of run.json uses.

The status names (:data:`COMPLETE`, :data:`DIVERGED`, :data:`INTERRUPTED`, which the driver loop
sets, and :data:`RUNNING`, :data:`FAILED`, which only run.json holds), the :class:`Outcome` that
:func:`flexilc.run.driver.iterate_trials` fills and a :class:`~flexilc.run.history.History` holds,
and :func:`status_reason`, the words for why a run is not complete (``flexilc figures``, ``view``,
``collect`` and ``learn-step`` all say it so).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import asdict, dataclass, field

from flexilc.errors import DivergenceError

#: Every trial ran.
COMPLETE = "complete"
#: A trial left the admissible set, or the learner could not compute the next input.
DIVERGED = "diverged"
#: SIGINT or SIGTERM stopped the run after a finished trial.
INTERRUPTED = "interrupted"
#: run.json while the run goes on (or after it was killed).
RUNNING = "running"
#: The run stopped on an error; run.json's ``error`` says which.
FAILED = "failed"
#: Statuses of a run whose files are complete (a diverged run holds its finished trials).
READABLE = (COMPLETE, DIVERGED)


@dataclass
class Outcome:
    """How a run of trials ended: filled in by :func:`~flexilc.run.driver.iterate_trials` as it goes.

    Attributes
    ----------
    status : str
        :data:`COMPLETE`, :data:`DIVERGED` or :data:`INTERRUPTED`.
    diverged_trial : int or None
        1-based trial that diverged (it is not among the finished trials).
    diverged_t : float or None
        Time of its first inadmissible sample, s (0 when the learner could not compute its input).
    diverged_reason : str or None
        What was seen: a non-finite state, a link angle beyond the bound, the learner's error.
    learner_notes : list of str
        What the learner reported on the way, each "trial <k>: …" (a constrained update that fell back).
    """

    status: str = COMPLETE
    diverged_trial: int | None = None
    diverged_t: float | None = None
    diverged_reason: str | None = None
    learner_notes: list[str] = field(default_factory=list)

    def diverge(self, trial: int, t: float, reason: str) -> None:
        """End the run as diverged in ``trial`` (1-based) at ``t`` (s), for ``reason``."""
        self.status, self.diverged_trial, self.diverged_t, self.diverged_reason = DIVERGED, trial, t, reason

    def fields(self) -> dict:
        """The fields as run.json holds them."""
        return asdict(self)


def status_reason(info: Mapping) -> str:
    """Why the run that run.json ``info`` describes is not complete ("" when it is), in its own words.

    ``running``: still running or killed; ``failed``: its ``error``; ``interrupted``: the signal and
    the finished trials; ``diverged``: the trial, time and reason (worded as
    :class:`~flexilc.errors.DivergenceError`). The status itself is not repeated: ``check_run`` says
    ``status <status>: <reason>``, ``collect`` ``job <n> <status>: <reason>``.
    """
    status = info.get("status")
    if status == COMPLETE:
        return ""
    if status == DIVERGED:
        return str(DivergenceError(info.get("diverged_trial"), info.get("diverged_t") or 0.0, info.get("diverged_reason")))
    if status == FAILED:
        return str(info.get("error", "see run.json"))
    if status == INTERRUPTED:
        return f"stopped by {info.get('signal') or 'a signal'} after {info.get('trials_completed', 0)} trials"
    if status == RUNNING:
        return "still running, or killed before its outputs were complete"
    return "not a status flexilc writes"

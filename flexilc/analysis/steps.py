"""Progress of an analysis: which of its steps runs now, for a caller's progress bar."""

from __future__ import annotations

from collections.abc import Callable

#: ``on_step(done, total, label)``: ``done`` of the analysis's ``total`` steps are finished and the
#: step ``label`` starts.
OnStep = Callable[[int, int, str], None]


class Steps:
    """Counts the steps of one analysis and reports each as it starts.

    Parameters
    ----------
    total : int
        Number of steps the analysis takes (a trial loop of K trials counts K).
    on_step : OnStep or None
        Called as each step starts; None reports nothing.
    """

    def __init__(self, total: int, on_step: OnStep | None = None):
        self.total, self.on_step, self.done = total, on_step, 0

    def __call__(self, label: str) -> None:
        """The step ``label`` starts; every earlier one is finished."""
        if self.on_step is not None:
            self.on_step(self.done, self.total, label)
        self.done += 1

    def trials(self, what: str, trials: int) -> Callable[[int], None]:
        """Report trial 1 of a loop of ``trials`` ("simulating", "predicting") as starting, and return the
        ``on_trial(k)`` to call after trial k finishes, which reports trial k + 1."""
        self(f"{what} trial 1/{trials}")

        def on_trial(k: int) -> None:
            if k < trials:
                self(f"{what} trial {k + 1}/{trials}")

        return on_trial


class Chain:
    """Reports two analyses run one after the other as one: the first's steps, then ``extra`` more.

    Pass :meth:`first` as the first analysis's ``on_step`` and :meth:`second` as the next one's (whose
    own total is ``extra``); ``on_step`` then sees one count from 0 to the sum of both totals.
    """

    def __init__(self, on_step: OnStep | None, extra: int):
        self.on_step, self.extra, self.offset = on_step, extra, 0

    def first(self, done: int, total: int, label: str) -> None:
        self.offset = total
        if self.on_step is not None:
            self.on_step(done, total + self.extra, label)

    def second(self, done: int, total: int, label: str) -> None:
        if self.on_step is not None:
            self.on_step(self.offset + done, self.offset + total, label)

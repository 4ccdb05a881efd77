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

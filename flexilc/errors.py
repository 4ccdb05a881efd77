"""Exceptions that the command line turns into one clear line and an exit status."""


class ConfigError(ValueError):
    """A user-supplied value is invalid (exit status 2). The message names the value."""


class OutputError(OSError):
    """A file could not be written: a full disk, a file-size limit, a lost directory (exit status 2).

    An :class:`OSError`, so a caller that handles those handles this one too.

    Parameters
    ----------
    path : str or Path
        The file being written, by its final name (not the ``.partial`` one it was written under).
    reason : str
        The operating system's reason, e.g. ``No space left on device``.
    """

    def __init__(self, path, reason: str):
        self.path = str(path)
        self.reason = reason
        super().__init__(f"cannot write {path}: {reason}")

    def __reduce__(self):  # pickled whole, so a sweep job's failed write crosses process boundaries
        return type(self), (self.path, self.reason)


class LearnerError(RuntimeError):
    """A learner could not compute the next input (e.g. its own model left the admissible set).

    The driver ends the run there, keeps the finished trials and reports the run as diverged.
    """


class DivergenceError(RuntimeError):
    """A trial left the admissible state set (exit status 3).

    Parameters
    ----------
    trial : int
        1-based trial number that diverged.
    t : float
        Time within the trial, s, of the first inadmissible sample.
    reason : str
        What was seen (non-finite state or a link angle beyond the bound).
    """

    def __init__(self, trial: int, t: float, reason: str):
        self.trial = trial
        self.t = t
        self.reason = reason
        super().__init__(f"trial {trial} diverged at t = {t:.4f} s: {reason}")

    def __reduce__(self):  # pickled whole, so a sweep job's divergence crosses process boundaries
        return type(self), (self.trial, self.t, self.reason)


class Interrupted(RuntimeError):
    """SIGINT or SIGTERM ended a run early; the finished trials were written (exit status 130)."""

"""SIGINT and SIGTERM as a request to stop after the current trial, not a traceback mid-write."""

from __future__ import annotations

import signal
import threading


class StopRequest:
    """Set by the first SIGINT or SIGTERM; a second one interrupts at once (Python's default).

    Use as ``with StopRequest() as stop: exp.run(should_stop=stop)``. A request lasts for the
    process, so the later jobs of a sweep in the same process stop before their first trial.
    Outside the main thread (some launchers' workers) no handler can be installed.
    """

    #: The signal received in this process, if any.
    signal: int | None = None

    def __init__(self):
        self._old: dict = {}

    def __call__(self) -> bool:
        return StopRequest.signal is not None

    def _handle(self, signum, frame):
        StopRequest.signal = signum
        for sig, old in self._old.items():  # a second signal acts at once
            signal.signal(sig, old)

    def __enter__(self) -> StopRequest:
        if threading.current_thread() is threading.main_thread():
            for sig in (signal.SIGINT, signal.SIGTERM):
                self._old[sig] = signal.signal(sig, self._handle)
        return self

    def __exit__(self, *exc) -> None:
        for sig, old in self._old.items():
            signal.signal(sig, old)
        self._old.clear()

    @property
    def name(self) -> str:
        return signal.Signals(StopRequest.signal).name if StopRequest.signal is not None else ""

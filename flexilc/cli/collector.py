"""Python's garbage collector while a flexilc command runs.

Starting a run allocates millions of objects (the libraries' imports, Hydra's composition, the kernels'
dispatchers), and at Python's default threshold (a collection of the youngest generation every 700 net
allocations, an older one every tenth of those) its collections walked them again and again: 380 of them, 0.19 s
of a 1.5 s ``flexilc run trials=1``, against 26 (0.07 s) at :data:`GC_THRESHOLD`. At the process's end the
interpreter collects once more over everything it holds, 0.2-0.35 s more; :func:`freeze_at_exit` spares that
(the files are closed by then).
"""

from __future__ import annotations

import atexit
import contextlib
import gc

#: Net allocations between two collections of the youngest generation while flexilc runs (Python's default 700).
GC_THRESHOLD = 10_000


@contextlib.contextmanager
def fewer_collections():
    """Run the block with the youngest generation's threshold at :data:`GC_THRESHOLD`; the old one after it."""
    threshold = gc.get_threshold()
    gc.set_threshold(GC_THRESHOLD, *threshold[1:])
    try:
        yield
    finally:
        gc.set_threshold(*threshold)


def freeze_at_exit() -> None:
    """Freeze the heap (``gc.freeze``) when the process exits, before the interpreter's last collections, which then
    skip it; registered once however often this is called."""
    atexit.unregister(gc.freeze)
    atexit.register(gc.freeze)

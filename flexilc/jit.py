"""numba's ``njit`` with an on-disk cache that repairs a damaged entry instead of failing on it.

numba keeps each cached function as an index file (``<name>-<line>.pyXY.nbi``: pickled
signatures and the data file of each) and data files (``.nbc``: pickled machine code), in the
``__pycache__`` beside its source or under ``NUMBA_CACHE_DIR``, and trusts them: an index
truncated by a crash or a full disk, or a file that is not numba's, makes every later load raise
(``UnpicklingError: pickle data was truncated``) until someone deletes the folder.
:class:`HealingCache` takes an entry it cannot load for a miss: it prints one warning line, writes
an empty index in its place, and numba compiles the function again and saves it there as usual,
so the next process loads it. Every compiled function of flexilc is cached this way
(:func:`njit_cached`, and :mod:`flexilc.sim.kernel_cache` for the kernels made per plant).
"""

from __future__ import annotations

import sys

from numba import njit
from numba.core.caching import FunctionCache


class HealingCache(FunctionCache):
    """numba's cache of one function; an entry that fails to load (index, data or rebuild) is a miss
    that rewrites the index, with one warning line on stderr naming the function and the file."""

    def _load_overload(self, sig, target_context):
        try:
            return super()._load_overload(sig, target_context)
        except Exception as exc:  # unpickling a damaged or foreign file can raise nearly anything
            reason = " ".join(f"{type(exc).__name__}: {exc}".split())
            print(f"flexilc: warning: the numba cache of {self._py_func.__qualname__} is damaged ({reason}; "
                  f"{self._cache_file._index_path}): compiling it again and rewriting the cache", file=sys.stderr)
            try:
                self.flush()  # an empty index in its place, into which numba saves the recompiled function
            except OSError:
                self.disable()  # the index cannot be rewritten: this process compiles without the cache
            return None


def njit_cached(**options):
    """Decorator: ``numba.njit(cache=True, **options)`` with a :class:`HealingCache`."""
    def decorate(py_func):
        dispatcher = njit(**options)(py_func)
        dispatcher._cache = HealingCache(py_func)
        return dispatcher
    return decorate

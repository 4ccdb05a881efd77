"""numba's ``njit`` with an on-disk cache that repairs a damaged entry instead of failing on it.

numba keeps each cached function as an index file (``<name>-<line>.pyXY.nbi``: pickled
signatures and the data file of each) and data files (``.nbc``: pickled machine code), in the
``__pycache__`` beside its source or under ``NUMBA_CACHE_DIR``, and trusts them: an index
truncated by a crash or a full disk, or a file that is not numba's, makes every later load raise
(``UnpicklingError: pickle data was truncated``) until someone deletes the folder.
:class:`HealingCache` takes an entry it cannot load for a miss: it prints one warning line, writes
an empty index in its place, and numba compiles the function again and saves it there as usual,
so the next process loads it. Every compiled function of flexilc is cached this way:
:func:`njit_cached` for a function of a module, :func:`cached_njit` for one a factory makes.

numba's own ``cache=True`` cannot serve a function made by a factory (the RK4 kernels built around a
plant's ``accel`` and a reference's ``evaluate``, a reference's sampler): it keys a closure by a pickle
of its closed-over values, which differs in every process, so each start recompiles (about 2 s) and
adds files. :func:`cached_njit` keys the cache by the functions it is built around instead: one index
file per set of them (``<function>__<their names>-<line>.nbi``: the function's qualified name holds their names)
and, in the key, the stamps of their source files (:func:`source_stamp`), so editing a plant or a reference
recompiles.

Every compiled function releases the GIL (:data:`DEFAULTS`, ``nogil=True``; the machine code is the same,
only the call's wrapper differs): :class:`flexilc.experiment.batch.Batch` runs experiments on threads
whose kernels then overlap. numba's cache key holds no compile option, so :data:`DEFAULTS` is in the key
of every entry: an entry compiled with other defaults (holding the GIL) is a miss, not loaded.
"""

from __future__ import annotations

import hashlib
import inspect
import os
import sys

from numba import njit
from numba.core.caching import FunctionCache

#: Options every compiled function of flexilc gets unless it says otherwise; part of every cache key.
DEFAULTS = {"nogil": True}


def _defaults_key() -> str:
    return hashlib.sha256(repr(sorted(DEFAULTS.items())).encode()).hexdigest()


class HealingCache(FunctionCache):
    """numba's cache of one function; an entry that fails to load (index, data or rebuild) is a miss
    that rewrites the index, with one warning line on stderr naming the function and the file. The key
    is numba's with :data:`DEFAULTS` added."""

    def _index_key(self, sig, codegen):
        return (*super()._index_key(sig, codegen), _defaults_key())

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
    """Decorator: ``numba.njit(cache=True, **DEFAULTS, **options)`` with a :class:`HealingCache`."""
    def decorate(py_func):
        dispatcher = njit(**{**DEFAULTS, **options})(py_func)
        dispatcher._cache = HealingCache(py_func)
        return dispatcher
    return decorate



def source_stamp(func) -> str:
    """Modification time and size of the file that defines ``func`` (a Python or numba function)."""
    path = inspect.getsourcefile(getattr(func, "py_func", func))
    st = os.stat(path)
    return f"{path}:{st.st_mtime_ns}:{st.st_size}"


class _BuiltAroundCache(HealingCache):
    """A :class:`HealingCache` whose key holds ``name`` and ``stamp`` (its index file is named after the function's
    qualified name, which holds ``name``: :func:`cached_njit`)."""

    def __init__(self, py_func, name: str, stamp: str):
        self._around = f"{name}|{stamp}".encode()
        super().__init__(py_func)

    def _index_key(self, sig, codegen):
        digest = hashlib.sha256
        return (sig, codegen.magic_tuple(),
                (digest(self._py_func.__code__.co_code).hexdigest(), digest(self._around).hexdigest()), _defaults_key())


def cached_njit(py_func, around, **options):
    """``njit(py_func, **DEFAULTS, **options)`` for a function a factory made around the numba functions ``around``
    (a plant's ``accel``, a reference's ``evaluate``, each defined in a module), cached on disk per
    ``around``: their module and name name the index file, the stamps of their source files are in its key.

    The function's qualified name gets ``around``'s names too, and so its machine code's symbol: numba names a
    symbol by the qualified name and a counter of the compiling process, so the same factory's kernel for two
    plants, each compiled in a process of its own, could carry one name, and the second of the two loaded into a
    process then ran the first's code (the paper arm's RK4-step Jacobians computed with the planar chain's step,
    after a model-based run on the chain in the same process)."""
    name = "-".join(f"{f.py_func.__module__}.{f.py_func.__qualname__}".replace(".", "_") for f in around)
    py_func.__qualname__ = f"{py_func.__qualname__}__{name}"
    dispatcher = njit(**{**DEFAULTS, **options})(py_func)
    dispatcher._cache = _BuiltAroundCache(py_func, name, "|".join(source_stamp(f) for f in around))
    return dispatcher

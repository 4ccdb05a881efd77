"""An on-disk numba cache per plant for kernels that a factory compiles around a plant's ``accel``.

Numba's own ``cache=True`` cannot serve a kernel made by a factory: it keys a closure by a
pickle of its closed-over values, which differs in every process, so each start recompiles
(about 2 s) and adds files. :func:`cached_njit` keys the cache by the plant instead: one index
file per plant (``<kernel>-<plant>.nbi`` beside numba's usual files, or under ``NUMBA_CACHE_DIR``)
and, in the key, the stamp of the plant's source file, so editing the plant recompiles it. A damaged
or foreign cache file is one warning line and a recompile that rewrites it
(:class:`flexilc.jit.HealingCache`).
"""

from __future__ import annotations

import hashlib
import inspect
import os

from numba import njit
from numba.core.caching import IndexDataCacheFile

from flexilc.jit import HealingCache


def source_stamp(func) -> str:
    """Modification time and size of the file that defines ``func`` (a Python or numba function)."""
    path = inspect.getsourcefile(getattr(func, "py_func", func))
    st = os.stat(path)
    return f"{path}:{st.st_mtime_ns}:{st.st_size}"


class _PlantCache(HealingCache):
    def __init__(self, py_func, plant_key: str, plant_stamp: str):
        self._plant = f"{plant_key}|{plant_stamp}".encode()
        super().__init__(py_func)
        self._cache_file = IndexDataCacheFile(cache_path=self._cache_path,
                                              filename_base=f"{self._impl.filename_base}-{plant_key}",
                                              source_stamp=self._impl.locator.get_source_stamp())

    def _index_key(self, sig, codegen):
        digest = hashlib.sha256
        return (sig, codegen.magic_tuple(),
                (digest(self._py_func.__code__.co_code).hexdigest(), digest(self._plant).hexdigest()))


def cached_njit(py_func, plant_key: str, plant_stamp: str, **options):
    """``njit(py_func, **options)`` with the per-plant on-disk cache described above."""
    dispatcher = njit(**options)(py_func)
    dispatcher._cache = _PlantCache(py_func, plant_key, plant_stamp)
    return dispatcher

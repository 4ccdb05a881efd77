"""The C allocator's hold on freed memory (glibc's ``malloc``; where the C library is another, both do nothing).

A run kept in memory writes its history into arrays of a few MB (the paper's arm, 30 trials: the states 5.5 MB,
the errors 4.1 MB, 13 MB in all). glibc hands memory of that size back to the system when it is freed (a chunk
over its mmap threshold is unmapped, free memory at the heap's top over its trim threshold is trimmed), and its
dynamic thresholds did not settle for runs of one size: the next run faulted its pages in again, about 2 000
page faults, 7-9 ms of a 50 ms run of :data:`flexilc.apps.bench.RUN_COST` on a 2-core VM (pinning only one of the
two thresholds left 2 109 and 2 490). :func:`keep_freed_memory` pins both at the largest values glibc's own
adjustment reaches, so that arrays up to :data:`MMAP_THRESHOLD` come from the heap and what a run frees stays for
the next (no fault); :func:`release_memory` hands the free heap back.
"""

from __future__ import annotations

import ctypes

#: ``mallopt`` parameters (glibc's malloc.h).
M_TRIM_THRESHOLD, M_MMAP_THRESHOLD = -1, -3
#: Requests up to this many bytes are served from the heap: glibc's ``DEFAULT_MMAP_THRESHOLD_MAX`` on 64-bit.
MMAP_THRESHOLD = 32 * 2**20
#: Free memory at the top of the heap up to this many bytes stays with the process (glibc's dynamic rule: twice
#: the mmap threshold).
TRIM_THRESHOLD = 2 * MMAP_THRESHOLD


def _libc():
    """The C library's symbols as this process links them (None where ``dlopen(NULL)`` is not available)."""
    try:
        return ctypes.CDLL(None)
    except (OSError, TypeError):  # Windows: no handle for the process itself
        return None


def keep_freed_memory() -> bool:
    """Pin glibc's mmap threshold at :data:`MMAP_THRESHOLD` and its trim threshold at :data:`TRIM_THRESHOLD` for
    this process (its whole life: a flexilc command calls it once at its start). Returns whether the C library
    took both (False: not glibc, nothing changed)."""
    libc = _libc()
    if libc is None or not hasattr(libc, "mallopt"):
        return False
    return bool(libc.mallopt(M_MMAP_THRESHOLD, MMAP_THRESHOLD)) and bool(libc.mallopt(M_TRIM_THRESHOLD, TRIM_THRESHOLD))


def release_memory() -> None:
    """Hand the memory the allocator holds free back to the system (glibc's ``malloc_trim(0)``; nothing elsewhere)."""
    libc = _libc()
    if libc is not None and hasattr(libc, "malloc_trim"):
        libc.malloc_trim(0)

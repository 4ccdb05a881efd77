"""The figures of a trial over its samples (maxima, sums of squares, saturated samples) in one compiled pass.

Kept apart from :mod:`flexilc.run.history`, which readers of saved runs import (``flexilc collect``,
``flexilc view``) without numba: this module loads it when a History first computes its figures.
"""

from __future__ import annotations

import numpy as np

from flexilc.jit import njit_cached


@njit_cached()
def over_samples(a, above):  # pragma: no cover - compiled
    """Per row b and joint j of ``a`` (B, N, n), over the N samples: max |a| (NaN if any sample is), the sum
    of a² added sample after sample, and the number of samples with |a| > ``above[j]``; each (B, n)."""
    B, N, n = a.shape
    peak, squares, beyond = np.empty((B, n)), np.zeros((B, n)), np.zeros((B, n))
    for b in range(B):
        for j in range(n):
            peak[b, j] = abs(a[b, 0, j])
        for k in range(N):
            for j in range(n):
                x = a[b, k, j]
                m = abs(x)
                if m > peak[b, j] or np.isnan(m):
                    peak[b, j] = m
                squares[b, j] += x * x
                if m > above[j]:
                    beyond[b, j] += 1.0
    return peak, squares, beyond

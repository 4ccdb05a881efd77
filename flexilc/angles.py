"""Angles are radians: an angle beyond the admissible bound is most likely in degrees.

One check for every angle a user supplies (the reference's ``q0`` and ``q_final`` at build time,
a measured log's ``q`` in ``flexilc learn-step``), so both say the same thing.
"""

from __future__ import annotations

import numpy as np

from flexilc.errors import ConfigError


def check_radians(q, bound: float, where: str) -> None:
    """Refuse link angles beyond ``bound``, suggesting they are in degrees.

    Parameters
    ----------
    q : array_like
        Link angles, rad, shape (n,) or (N, n): the last axis is the joint.
    bound : float
        Largest admissible |q|, rad (``sim.q_bound``).
    where : str
        What ``q`` is, as the message starts: ``reference.q_final`` or ``<file>: column 'q'``.

    Raises
    ------
    ConfigError
        ``<where>, joint <j>: |q| = 90 beyond sim.q_bound = 20 rad (degrees instead of rad?)`` for
        the largest |q|.
    """
    q = np.atleast_1d(np.asarray(q, dtype=float))
    worst = np.unravel_index(np.argmax(np.abs(q)), q.shape)
    if abs(q[worst]) > bound:
        raise ConfigError(f"{where}, joint {worst[-1] + 1}: |q| = {abs(q[worst]):.4g} beyond sim.q_bound = "
                          f"{bound:g} rad (degrees instead of rad?)")

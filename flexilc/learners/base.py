"""The one learner interface every learning law implements.

A learner maps the most recent inputs and measured errors to the next input. It never calls
the true plant, so the same object can drive a real arm; a model-based learner is handed its
own nominal model at construction and may simulate or linearise that model only.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Protocol, runtime_checkable

import numpy as np


@runtime_checkable
class Learner(Protocol):
    """What the driver, ``analyze`` and the writers need of a learning law.

    Attributes
    ----------
    order : int
        How many past trials :meth:`next_input` uses (p of eq. 7; 1 for the model-based laws).
    """

    order: int

    def next_input(self, past_inputs: Sequence[np.ndarray], past_errors: Sequence[np.ndarray]) -> np.ndarray:
        """v_{k+1} (N·m, shape (N, n)) from v_k, v_{k−1}, … (each (N, n)) and the measured
        (e_q, e_dq, e_ddq) of the same trials (each (3, N, n)), most recent first."""
        ...

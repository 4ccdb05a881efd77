"""What a desired link trajectory q_d(t) is to flexilc: the :class:`Reference` base class.

A reference class names its compiled ``evaluate(p, t, qd, dqd, ddqd)`` as the class attribute
``evaluate``, as a plant names its ``accel``: the RK4 kernels are compiled around it, once per
(plant class, reference class) (:func:`flexilc.sim.kernel.compiled_for`), and :meth:`Reference.sample`
runs it over a time grid, compiled once per reference class. :class:`flexilc.reference.cosine.CosineReference`
is the paper's.
"""

from __future__ import annotations

import numpy as np

from flexilc.errors import ConfigError
from flexilc.jit import cached_njit


class Reference:
    """Base of the desired link trajectories.

    A subclass (typically a frozen dataclass of its parameters) provides

    - ``n_joints`` (int): number of joints n;
    - ``t_end`` (float, s): end of the move, after which q_d stays where it is; ``flexilc analyze``
      takes the middle pose of the move at t_end / 2;
    - ``kernel_params()``: its parameters packed into a float64 array ``p``;
    - ``evaluate``: a numba function ``evaluate(p, t, qd, dqd, ddqd)`` (``inline="always"``) writing
      q_d(t), dq_d(t), ddq_d(t) (rad, rad/s, rad/s², each shape (n,)) for one time t (s), as a class
      attribute (``evaluate = staticmethod(evaluate)``).
    """

    def sample(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """q_d, dq_d, ddq_d at times ``t`` (s, shape (N,)); each of shape (N, n), rad, rad/s, rad/s²."""
        t = np.ascontiguousarray(t, dtype=float)
        out = np.empty((3, len(t), self.n_joints))
        sampler(type(self))(self.kernel_params(), t, out)
        return out[0], out[1], out[2]


_SAMPLERS: dict[type, object] = {}


def sampler(cls: type):
    """The compiled ``sample(p, t, out)`` of reference class ``cls``: its ``evaluate`` at every time of
    ``t`` (shape (N,)) into ``out`` (shape (3, N, n)); compiled (or loaded from disk) once per class and process."""
    if cls not in _SAMPLERS:
        evaluate = compiled_evaluate(cls)

        def sample(p, t, out):
            for j in range(t.shape[0]):
                evaluate(p, t[j], out[0, j], out[1, j], out[2, j])
        _SAMPLERS[cls] = cached_njit(sample, (evaluate,))
    return _SAMPLERS[cls]


def compiled_evaluate(cls: type):
    """``cls.evaluate``, the numba function the kernels and :meth:`Reference.sample` are compiled around.

    Raises
    ------
    ConfigError
        If the class names none (a reference is never evaluated by another reference's formula).
    """
    evaluate = getattr(cls, "evaluate", None)
    if not hasattr(evaluate, "py_func"):
        raise ConfigError(f"reference {cls.__name__} has no compiled `evaluate`: give the class an `evaluate` attribute, "
                          "a numba function evaluate(p, t, qd, dqd, ddqd) (see flexilc/reference/cosine.py)")
    return evaluate

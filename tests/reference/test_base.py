"""flexilc.reference.base: a reference class samples q_d(t) by its own compiled ``evaluate``."""

from dataclasses import dataclass

import numpy as np
import pytest
from numba import njit

from flexilc.errors import ConfigError
from flexilc.reference import CosineReference, Reference
from flexilc.reference.base import compiled_evaluate, sampler


@njit(inline="always")
def ramp(p, t, qd, dqd, ddqd):
    for i in range(qd.shape[0]):
        qd[i], dqd[i], ddqd[i] = p[0] * t, p[0], 0.0


@njit(inline="always")
def parabola(p, t, qd, dqd, ddqd):
    for i in range(qd.shape[0]):
        qd[i], dqd[i], ddqd[i] = p[0] * t * t, 2.0 * p[0] * t, 2.0 * p[0]


@dataclass(frozen=True)
class Ramp(Reference):
    rate: float = 2.0
    n_joints = 2
    t_end = 1.0
    evaluate = staticmethod(ramp)

    def kernel_params(self):
        return np.array([self.rate])


@dataclass(frozen=True)
class Parabola(Ramp):
    evaluate = staticmethod(parabola)


def test_each_class_samples_its_own_evaluate():
    """Two classes of one module, one derived from the other: each sampler is compiled (and cached on disk)
    around its own class's function, never the other's."""
    t = np.linspace(0.0, 1.0, 11)
    for ref, (q, dq, ddq) in [(Ramp(), (2 * t, 2 + 0 * t, 0 * t)), (Parabola(), (2 * t**2, 4 * t, 4 + 0 * t))]:
        sampled = ref.sample(t)
        for got, want in zip(sampled, (q, dq, ddq), strict=True):
            assert got.shape == (11, 2)
            np.testing.assert_array_equal(got, np.stack([want, want], axis=1))
    assert sampler(Ramp) is not sampler(Parabola) and sampler(Ramp) is sampler(Ramp)


def test_a_class_without_a_compiled_evaluate_is_one_error():
    @dataclass(frozen=True)
    class Plain(Ramp):
        evaluate = staticmethod(ramp.py_func)  # the Python function, not numba's

    with pytest.raises(ConfigError, match="reference Plain has no compiled `evaluate`: give the class an `evaluate` attribute"):
        Plain().sample(np.zeros(1))
    assert compiled_evaluate(CosineReference) is CosineReference.evaluate

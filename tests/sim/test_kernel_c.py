"""The C twin of the trial kernel (flexilc/sim/kernel_c.c, timed by ``flexilc bench``) models the same drive clip."""

import ctypes
from dataclasses import replace

import numpy as np
import pytest

from flexilc.apps.bench import _compile_c


def test_the_c_twin_clips_the_torque_as_the_compiled_kernel_does(tmp_path, default_setup):
    dll, why = _compile_c(tmp_path)
    if dll is None:
        pytest.skip(why)
    base = default_setup.nominal
    for loop in (base, replace(base, plant=replace(base.plant, u_max=(2.0, 1.5)))):
        N = loop.grid.n_samples
        x0, v = loop.initial_state(), np.zeros((N, 2))
        res = loop.simulate(x0, v)
        X, DDQ, U = np.empty((N, 8)), np.empty((N, 2)), np.empty((N, 2))
        arrays = [np.ascontiguousarray(a, dtype=np.float64) for a in (*loop.kernel_args, x0, v)]
        ptr = ctypes.POINTER(ctypes.c_double)
        assert dll.rk4_trial(*(a.ctypes.data_as(ptr) for a in arrays), N, loop.grid.dt,
                             *(a.ctypes.data_as(ptr) for a in (X, DDQ, U))) == -1
        assert np.abs(X - res.x).max() < 1e-9 and np.abs(U - res.u).max() < 1e-6
    assert np.abs(U).max() > 10 * 2.0  # the commanded torque, beyond the limit the C twin applied

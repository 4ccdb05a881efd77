"""Compiled fixed-step RK4 for one trial of an elastic-joint arm under linear feedback.

Conventions (MODEL.md): the learning input v is held over each step (zero-order hold),
the feedback law and the reference are evaluated at every stage time, and the measured
signals at sample j are the state x(t_j) and the link acceleration given by the model at
x(t_j) and v(t_j), which is also the first RK4 stage.

The drive: the commanded motor torque u = feedback + v (v includes any feed-forward) is applied
as clip(u, −u_max, u_max), at every stage, as a saturating drive does; the limits are row 5 of the
``fb`` array (:attr:`flexilc.sim.trial.ClosedLoop.kernel_args`), ``inf`` where a joint has none, so
an unlimited arm takes the same arithmetic as before the clip (bit for bit) and no branch on a plant
code. The kernels record the commanded u; the applied torque is its clip.

Each plant class names its compiled accelerations as the class attribute ``accel``
(``accel(p, x, u, ddq, ddth)``, see :func:`flexilc.plant.two_link.accel`) and each reference class
its compiled q_d(t) as ``evaluate`` (``evaluate(p, t, qd, dqd, ddqd)``, :class:`flexilc.reference.Reference`).
:func:`compiled_for` builds a factory's kernels around the two (the closed loop's :class:`Stages`),
once per (plant class, reference class) and process, with an on-disk cache per pair
(:func:`flexilc.jit.cached_njit`): :func:`trial_kernel` here, the Jacobians of the trial map in
:mod:`flexilc.sim.ltv`. Binding the plant and the reference at compile time lets LLVM inline them: a
compiled function passed as an argument is recompiled in every process, and a runtime branch on a
plant code made a trial 2.2× slower than the C twin instead of about 1.1×.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numba import njit

from flexilc.errors import ConfigError
from flexilc.jit import cached_njit
from flexilc.reference.base import compiled_evaluate


@dataclass(frozen=True)
class Stages:
    """The closed loop of one (plant, reference) pair as functions that numba inlines into each kernel
    built on them: ``closed_loop`` (dx/dt and u at one stage) and ``rk4_stages_2_to_4`` (the rest of
    a step); their docstrings are in :func:`make_stages`."""

    closed_loop: object
    rk4_stages_2_to_4: object


def plant_accel(cls: type):
    """``cls.accel``, the numba function the kernels are compiled around.

    Raises
    ------
    ConfigError
        If the class names none (a plant without a kernel is never simulated with another plant's physics).
    """
    accel = getattr(cls, "accel", None)
    if not hasattr(accel, "py_func"):
        raise ConfigError(f"plant {cls.__name__} has no compiled kernel: give the class an `accel` attribute, "
                          "a numba function accel(p, x, u, ddq, ddth) (see flexilc/plant/two_link.py)")
    return accel


_STAGES: dict[tuple, Stages] = {}
_COMPILED: dict[tuple, object] = {}


def compiled_for(plant, reference, factory: Callable):
    """``factory(stages, cached)`` for the classes of ``plant`` and ``reference``, made once per process:
    ``stages`` are their :class:`Stages`, ``cached`` the decorator that compiles a kernel with the on-disk
    cache of the pair (each kernel compiles, or loads from disk, on its first call).

    Raises
    ------
    ConfigError
        If the plant class has no compiled ``accel`` or the reference class no compiled ``evaluate``.
    """
    key = (factory, type(plant), type(reference))
    if key not in _COMPILED:
        around = (plant_accel(type(plant)), compiled_evaluate(type(reference)))
        if around not in _STAGES:
            _STAGES[around] = make_stages(*around)
        _COMPILED[key] = factory(_STAGES[around], lambda func: cached_njit(func, around, error_model="numpy"))
    return _COMPILED[key]


def make_stages(plant_accel, reference_at) -> Stages:
    """The :class:`Stages` of the closed loop around ``plant_accel`` and ``reference_at`` (a reference's ``evaluate``)."""

    @njit(inline="always", error_model="numpy")
    def _closed_loop(p, fb, ref_p, t, x, v, j, dx, u, ua, ddq, ddth, qd, dqd, ddqd):
        """dx/dt of the closed loop at (t, x) with the held learning input v[j]; also writes the commanded
        torque u and the applied one ua = clip(u, −fb[5], fb[5]) (N·m, shape (n,))."""
        n = v.shape[1]
        reference_at(ref_p, t, qd, dqd, ddqd)
        for i in range(n):
            u[i] = (fb[0, i] * (qd[i] - x[i]) + fb[1, i] * (qd[i] - x[2 * n + i]) + fb[2, i] * dqd[i]
                    - fb[3, i] * x[n + i] - fb[4, i] * x[3 * n + i] + v[j, i])
            a, limit = u[i], fb[5, i]
            if a > limit:
                a = limit
            elif a < -limit:
                a = -limit
            ua[i] = a
        plant_accel(p, x, ua, ddq, ddth)
        for i in range(n):
            dx[i] = x[n + i]
            dx[n + i] = ddq[i]
            dx[2 * n + i] = x[3 * n + i]
            dx[3 * n + i] = ddth[i]

    @njit(inline="always", error_model="numpy")
    def _rk4_stages_2_to_4(p, fb, ref_p, t, x, v, j, dt, out, k1, k2, k3, k4, xs, u, ua, ddq, ddth, qd, dqd, ddqd):
        """Stages 2–4 of the RK4 step from (t, x), given its first stage k1, with the held input v[j];
        writes x(t + dt) into ``out`` (which may be ``x`` itself: x is read only before the last loop)."""
        nx = x.shape[0]
        h2 = 0.5 * dt
        for m in range(nx):
            xs[m] = x[m] + h2 * k1[m]
        _closed_loop(p, fb, ref_p, t + h2, xs, v, j, k2, u, ua, ddq, ddth, qd, dqd, ddqd)
        for m in range(nx):
            xs[m] = x[m] + h2 * k2[m]
        _closed_loop(p, fb, ref_p, t + h2, xs, v, j, k3, u, ua, ddq, ddth, qd, dqd, ddqd)
        for m in range(nx):
            xs[m] = x[m] + dt * k3[m]
        _closed_loop(p, fb, ref_p, t + dt, xs, v, j, k4, u, ua, ddq, ddth, qd, dqd, ddqd)
        for m in range(nx):
            out[m] = x[m] + dt / 6.0 * (k1[m] + 2.0 * k2[m] + 2.0 * k3[m] + k4[m])

    return Stages(closed_loop=_closed_loop, rk4_stages_2_to_4=_rk4_stages_2_to_4)


def trial_kernel(plant, reference):
    """The compiled :func:`rk4_trial <_make_trial>` of ``plant``'s and ``reference``'s classes (see :func:`compiled_for`)."""
    return compiled_for(plant, reference, _make_trial)


def _make_trial(stages: Stages, cached):
    """``rk4_trial`` on ``stages``, compiled by ``cached``."""
    _closed_loop, _rk4_stages_2_to_4 = stages.closed_loop, stages.rk4_stages_2_to_4

    @cached
    def rk4_trial(p, fb, ref_p, x0, v, dt, q_bound, X, DDQ, U):
        """Simulate one trial; fill X (N, 4n), DDQ (N, n) and U (N, n), the commanded torque, in place.

        Parameters
        ----------
        p : ndarray
            Packed plant parameters.
        fb : ndarray, shape (6, n)
            The drive: rows 0–4 the linear feedback gains (:class:`flexilc.sim.feedback.LinearFeedback`),
            row 5 the torque limits u_max, N·m (``inf``: none).
        ref_p : ndarray
            Packed reference parameters (the reference's ``kernel_params()``).
        x0 : ndarray, shape (4n,)
            Initial state.
        v : ndarray, shape (N, n)
            Learning input at the samples (plus any feed-forward), N·m.
        dt : float
            Step, s.
        q_bound : float
            Admissible |q_i|, rad.

        Returns
        -------
        int
            −1 when every sample is finite and within the bound, else the first bad sample j.
        """
        N, n = v.shape
        nx = x0.shape[0]
        x = x0.copy()
        xs = np.empty(nx)
        k1 = np.empty(nx)
        k2 = np.empty(nx)
        k3 = np.empty(nx)
        k4 = np.empty(nx)
        u = np.empty(n)
        ua = np.empty(n)
        ddq = np.empty(n)
        ddth = np.empty(n)
        qd = np.empty(n)
        dqd = np.empty(n)
        ddqd = np.empty(n)
        for j in range(N):
            t = j * dt
            for m in range(nx):
                X[j, m] = x[m]
            _closed_loop(p, fb, ref_p, t, x, v, j, k1, u, ua, ddq, ddth, qd, dqd, ddqd)
            bad = False
            for i in range(n):
                DDQ[j, i] = ddq[i]
                U[j, i] = u[i]
                if not (abs(x[i]) <= q_bound) or not np.isfinite(ddq[i]):
                    bad = True
            for m in range(nx):
                if not np.isfinite(x[m]):
                    bad = True
            if bad:
                return j
            if j == N - 1:
                break
            _rk4_stages_2_to_4(p, fb, ref_p, t, x, v, j, dt, x, k1, k2, k3, k4, xs, u, ua, ddq, ddth, qd, dqd, ddqd)
        return -1

    return rk4_trial

"""A plant and a reference type written outside flexilc: each a class of this module with its own numba
function and a YAML in a config directory of the test's own, put on Hydra's search path
(``hydra.searchpath=[file://…]``); `flexilc run` simulates them with no edit to any flexilc file."""

import os
import subprocess
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from numba import njit

from flexilc.experiment.experiment import Experiment
from flexilc.reference import Reference
from tests.helpers.ode import two_link_trial

pytestmark = pytest.mark.e2e  # flexilc runs in a child process

ROOT = Path(__file__).resolve().parents[2]


@njit(inline="always", error_model="numpy")
def one_link_accel(p, x, u, ddq, ddth):
    """m L² ddq = −m g L cos q + K (th − q) − F1 dq and J ddth = u − K (th − q) − Fm dth;
    p = (m, L, g, J, K, F1, Fm), x = (q, dq, th, dth)."""
    m, L, g, J, K, F1, Fm = p[0], p[1], p[2], p[3], p[4], p[5], p[6]
    spring = K * (x[2] - x[0])
    ddq[0] = (-m * g * L * np.cos(x[0]) + spring - F1 * x[1]) / (m * L * L)
    ddth[0] = (u[0] - spring - Fm * x[3]) / J


@dataclass(frozen=True)
class OneLinkArm:
    """One elastic joint driving a point mass m (kg) at the tip of a link of length L (m); q from the
    horizontal, gravity g (m/s²) along −y; rotor inertia J (kg·m²), stiffness K (N·m/rad), friction F1, Fm."""

    m: float
    L: float
    J: float
    K: float
    g: float = 9.8
    F1: float = 0.0
    Fm: float = 0.0
    n_joints = 1
    accel = staticmethod(one_link_accel)

    def kernel_params(self):
        return np.array([self.m, self.L, self.g, self.J, self.K, self.F1, self.Fm])

    def gravity(self, q):
        return np.array([self.m * self.g * self.L * np.cos(q[0])])

    def rest_state(self, q0):
        q0 = np.asarray(q0, dtype=float)
        return np.concatenate([q0, [0.0], q0 + self.gravity(q0) / self.K, [0.0]])

    def scaled(self, factors):
        return replace(self, **{k: f * getattr(self, k) for k, f in factors.items()})


def septic(t, q0, q1, t_end):
    """q_d, dq_d, ddq_d of the rest-to-rest move s(τ) = 35τ⁴ − 84τ⁵ + 70τ⁶ − 20τ⁷, τ = t / t_end ≤ 1, in NumPy."""
    tau = np.clip(np.asarray(t, dtype=float) / t_end, 0.0, 1.0)[..., None]
    s = tau**4 * (35 - 84 * tau + 70 * tau**2 - 20 * tau**3)
    ds = tau**3 * (140 - 420 * tau + 420 * tau**2 - 140 * tau**3) / t_end
    dds = tau**2 * (420 - 1680 * tau + 2100 * tau**2 - 840 * tau**3) / t_end**2
    step = np.asarray(q1, dtype=float) - np.asarray(q0, dtype=float)
    return q0 + step * s, step * ds, step * dds


@njit(inline="always", error_model="numpy")
def septic_evaluate(p, t, qd, dqd, ddqd):
    """The move of :func:`septic`, compiled; p = (t_end, q0…, q_final…)."""
    n, t_end = qd.shape[0], p[0]
    tau = min(max(t / t_end, 0.0), 1.0)
    s = tau**4 * (35.0 - 84.0 * tau + 70.0 * tau**2 - 20.0 * tau**3)
    ds = tau**3 * (140.0 - 420.0 * tau + 420.0 * tau**2 - 140.0 * tau**3) / t_end
    dds = tau**2 * (420.0 - 1680.0 * tau + 2100.0 * tau**2 - 840.0 * tau**3) / t_end**2
    for i in range(n):
        step = p[1 + n + i] - p[1 + i]
        qd[i], dqd[i], ddqd[i] = p[1 + i] + step * s, step * ds, step * dds


@dataclass(frozen=True)
class SepticMove(Reference):
    """From q0 to q_final (rad per joint) in t_end (s), C³: no step in acceleration or jerk at either end."""

    q0: tuple
    q_final: tuple
    t_end: float
    evaluate = staticmethod(septic_evaluate)

    @property
    def n_joints(self):
        return len(self.q0)

    def kernel_params(self):
        return np.array([self.t_end, *self.q0, *self.q_final])


@pytest.fixture(scope="module")
def conf(tmp_path_factory):
    """A config directory of the test's own: plant/one_link.yaml and reference/outside_septic.yaml (named
    apart from the shipped reference=septic, which a same-named file here would not override)."""
    root = tmp_path_factory.mktemp("conf")
    (root / "plant").mkdir()
    (root / "plant" / "one_link.yaml").write_text(f"_target_: {__name__}.OneLinkArm\nm: 0.5\nL: 1.0\nJ: 5.0\nK: 1000.0\n")
    (root / "reference").mkdir()
    (root / "reference" / "outside_septic.yaml").write_text(
        f"_target_: {__name__}.SepticMove\nq0: [-1.57, 2.967]\nq_final: [0.261, 0.8726]\nt_end: 2.5\n")
    return root


def flexilc_run(conf, out, *overrides) -> pd.DataFrame:
    """errors.parquet of `flexilc run` in a child process with ``conf`` on Hydra's search path."""
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    res = subprocess.run(["flexilc", "run", f"hydra.searchpath=[file://{conf}]", *overrides, "output.rerun=false",
                          "--quiet", f"hydra.run.dir={out}"], capture_output=True, text=True, env=env, timeout=600)
    assert res.returncode == 0 and res.stderr == "", res.stderr
    return pd.read_parquet(out / "errors.parquet").sort_values(["trial", "k", "joint"])


MOVE = ["reference.q0=[-1.0]", "reference.q_final=[0.2]", "reference.amplitude=null", "trials=3"]


def test_an_outside_plant_runs_as_the_shipped_chain_of_the_same_physics(conf, tmp_path):
    """The one-link arm of this module (its own accel) against the shipped planar chain with n = 1 and the same
    tip mass, link, rotor and spring: over 3 trials of the paper's third-order law, the same errors and inputs."""
    mine = flexilc_run(conf, tmp_path / "one_link", "plant=one_link", *MOVE)
    shipped = Experiment.from_overrides("plant=planar_chain", "plant.n=1", "plant.m=[0.5]", "plant.L=[1.0]", *MOVE).run()
    assert sorted(mine.joint.unique()) == [1] and sorted(mine.trial.unique()) == [1, 2, 3]
    for i, signal in enumerate(("e_q", "e_dq", "e_ddq")):
        np.testing.assert_allclose(mine[signal].to_numpy(), shipped.errors[:, i].ravel(), rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(mine.v.to_numpy(), shipped.v.ravel(), rtol=1e-9, atol=1e-12)
    assert np.abs(mine.e_q).max() > 0.01  # a real move, not a resting arm


def test_an_outside_reference_is_what_the_arm_follows(conf, tmp_path):
    """The septic move of this module (its own evaluate) on the paper's arm: trial 1's e_q = q_d − q, with
    q_d from the NumPy formula and q from scipy's integration of the same loop following that formula."""
    errors = flexilc_run(conf, tmp_path / "septic", "reference=outside_septic", "trials=1")
    loop = Experiment.from_overrides(f"hydra.searchpath=[file://{conf}]", "reference=outside_septic").nominal
    assert isinstance(loop.reference, SepticMove)
    t = loop.grid.t
    q0, q1 = (-1.57, 2.967), (0.261, 0.8726)
    qd, dqd, _ = septic(t, q0, q1, 2.5)
    x = two_link_trial(loop, t, lambda time: [a[0] for a in septic(np.array([time]), q0, q1, 2.5)[:2]])
    e_q = errors.e_q.to_numpy().reshape(len(t), 2)
    np.testing.assert_allclose(e_q, qd - x[:, :2], atol=1e-7)
    np.testing.assert_allclose(np.stack(loop.reference.sample(t)[:2]), np.stack([qd, dqd]), rtol=1e-12, atol=1e-12)
    assert np.abs(e_q).max() > 1e-3  # the arm lags the move: the comparison is not of zeros

"""The torque a reference needs on the nominal model (inverse dynamics of the elastic arm) against the drives'
limits: analytic cases, a forward simulation of the torque found, and the report at the start of run and in analyze."""

import json
from dataclasses import dataclass, replace

import numpy as np
import pytest

from flexilc.analysis.feasibility import feasibility, needed_torque, warning
from flexilc.plant import TwoLinkElastic, planar_chain
from flexilc.reference import CosineReference
from flexilc.sim import ClosedLoop, TimeGrid
from flexilc.sim.feedback import LinearFeedback
from tests.helpers.cli import cli_result
from tests.helpers.experiments import setup_for
from tests.helpers.groups import PAPER_ARM_JACOBIANS


def test_one_joint_arm_needs_the_analytic_torque():
    """One link (mass m at L, I = m L²) on a cosine move: u = J(ddq + τ''/K) + Fm(dq + τ'/K) + τ with
    τ = I ddq + m g L cos q + F1 dq and τ', τ'' by hand, to 1e-6 N·m (second-order differences at dt = 1 ms);
    the move starts with ddq_d(0) = A ω² from rest: a jump at t = 0 of I A ω²."""
    m, L, g, J, K, F1, Fm = 2.0, 0.5, 9.8, 0.1, 500.0, 0.3, 0.2
    q0, A, w = 0.3, 0.4, 3.0
    plant = planar_chain(1, m=m, L=L, g=g, J=J, K=K, F1=F1, Fm=Fm)
    t = TimeGrid(1e-3, 2.0).t
    need = needed_torque(plant, CosineReference(q0=(q0,), amplitude=(A,), omega=w, t_end=10.0, q_final=(q0,)), t)
    I, G = m * L**2, m * g * L  # noqa: E741
    q, dq, ddq = q0 + A * (1 - np.cos(w * t)), A * w * np.sin(w * t), A * w**2 * np.cos(w * t)
    d3, d4 = -A * w**3 * np.sin(w * t), -A * w**4 * np.cos(w * t)
    tau = I * ddq + G * np.cos(q) + F1 * dq
    dtau = I * d3 - G * np.sin(q) * dq + F1 * ddq
    ddtau = I * d4 - G * (np.cos(q) * dq**2 + np.sin(q) * ddq) + F1 * d3
    u = J * (ddq + ddtau / K) + Fm * (dq + dtau / K) + tau
    assert np.abs(need["u"][:, 0] - u).max() < 1e-6 and np.abs(u).max() > 5.0
    np.testing.assert_allclose(need["theta"][:, 0], q + tau / K, atol=1e-12)
    assert len(need["jumps"]) == 1 and need["jumps"][0][0] == 0.0
    assert need["jumps"][0][1][0] == pytest.approx(I * A * w**2, rel=1e-9) and need["smooth"].all()


def loop_for(plant, reference, T=1.0) -> ClosedLoop:
    return ClosedLoop(plant, LinearFeedback(np.zeros((5, plant.n_joints)), "none"), reference, TimeGrid(1e-3, T))


def test_an_arm_held_at_rest_needs_its_gravity_and_is_infeasible_where_gravity_exceeds_the_limit():
    pose = (0.3, 0.5)
    held = CosineReference(q0=pose, amplitude=(0.0, 0.0), omega=1.0, t_end=1.0, q_final=pose)
    plant = TwoLinkElastic(u_max=(30.0, 30.0))
    need = needed_torque(plant, held, TimeGrid(1e-3, 1.0).t)
    np.testing.assert_allclose(need["u"], np.broadcast_to(plant.gravity(np.array(pose)), need["u"].shape), atol=1e-9)
    assert need["jumps"] == []
    assert feasibility(loop_for(plant, held))["feasible"] is True
    report = feasibility(loop_for(replace(plant, u_max=(5.0, 5.0)), held))
    g1, g2 = plant.gravity(np.array(pose))
    assert g1 > 5.0 > g2 and report["feasible"] is False
    one, two = report["joints"]
    assert one["peak_u"] == pytest.approx(g1) and one["excess"] == pytest.approx(g1 - 5.0) and one["frac_beyond"] == 1.0
    assert one["t_beyond"] == [0.0, 1.0] and two["t_beyond"] is None and two["frac_beyond"] == 0.0
    line = warning(report)
    assert f"joint 1 needs {g1:.4g} N·m at t = 0 s (u_max 5 N·m" in line and "joint 2" not in line and "\n" not in line
    free = feasibility(loop_for(TwoLinkElastic(), held))
    assert free["feasible"] is None and warning(free) is None


def test_the_torque_found_drives_the_open_loop_arm_along_the_reference():
    """The paper's move up to its kink at t_end = 2.5 s, from the state the inverse dynamics gives at t = 0 (θ, dθ):
    with no feedback and the torque found as the feed-forward, the simulated links follow q_d to 1e-5 rad."""
    base = setup_for("sim.T=2.4").nominal
    loop = replace(base, feedback=LinearFeedback(np.zeros((5, 2)), "none"))
    t = loop.grid.t
    need = needed_torque(loop.plant, loop.reference, t)
    q, dq, _ = loop.reference.sample(t)
    dtheta = np.gradient(need["theta"], loop.grid.dt, axis=0, edge_order=2)
    x0 = np.concatenate([q[0], dq[0], need["theta"][0], dtheta[0]])
    u = need["u"]
    held = 0.5 * (u + np.vstack([u[1:], u[-1:]]))  # the kernel holds the input over a step: its mid-step value
    res = replace(loop, feedforward=held).simulate(x0, np.zeros_like(u))
    assert res.ok and np.abs(res.x[:, :2] - q).max() < 1e-5  # 1.0e-6 rad measured; 2.7e-3 rad with u held from the step start


@pytest.mark.e2e  # flexilc analyze and run through their entry point
@PAPER_ARM_JACOBIANS
def test_twice_the_paper_speed_under_30_Nm_is_reported_by_analyze_and_at_the_start_of_run(capsys, tmp_path):
    """Must-show 5: reference.omega=2.52 reference.t_end=1.25 plant.u_max=[30]: one warning line naming the joints,
    the time and the torque needed, in run (which goes on, exit 0) and analyze; the report in run.json, analysis.json."""
    args = ["reference.omega=2.52", "reference.t_end=1.25", "plant.u_max=[30]", "output.progress=never"]
    runs = {cmd: cli_result(capsys, cmd, *args, *extra, f"hydra.run.dir={tmp_path / cmd}")
            for cmd, extra in (("run", ["trials=1", "output.rerun=false"]),
                               ("analyze", ["learner=norm_optimal", "trials=2", "sim.T=1.5"]))}
    for res in runs.values():
        assert res.returncode == 0, res.stderr
        lines = [line for line in res.stderr.splitlines() if "infeasible" in line]
        assert len(lines) == 1 and lines[0].startswith("flexilc: warning: the reference is infeasible under plant.u_max")
        assert "joint 1 needs 33.58 N·m at t = 0 s (u_max 30 N·m, 3.58 N·m over" in lines[0], lines[0]
        assert "joint 2 needs 34.99 N·m at t = 0 s" in lines[0] and "jumps at t = 0, 1.25 s" in lines[0]
    run_report = json.loads((tmp_path / "run" / "run.json").read_text())["feasibility"]
    analysis_report = json.loads((tmp_path / "analyze" / "analysis.json").read_text())["feasibility"]
    for report in (run_report, analysis_report):
        assert report["feasible"] is False and [j["t_peak"] for j in report["joints"]] == [0.0, 0.0]
        assert report["joints"][0]["peak_u"] == pytest.approx(33.58, abs=0.01)
    assert json.loads((tmp_path / "run" / "run.json").read_text())["status"] == "complete"


def test_a_plant_without_inverse_dynamics_is_not_checked_and_says_why():
    """A plug-in arm need not give mass_matrix and bias: the report is 'not computed', naming what it lacks,
    with no verdict and no warning, and the loop still runs."""
    @dataclass(frozen=True)
    class Bare:
        inner: TwoLinkElastic
        n_joints = 2
        accel = TwoLinkElastic.accel
        u_max = None

        def kernel_params(self):
            return self.inner.kernel_params()

        def rest_state(self, q0):
            return self.inner.rest_state(q0)

    paper = TwoLinkElastic()
    loop = loop_for(Bare(paper), CosineReference(q0=(-1.57, 2.967), amplitude=(0.916, -1.047), omega=1.26, t_end=2.5,
                                                 q_final=(0.261, 0.8726)))
    report = feasibility(loop)
    assert report["feasible"] is None and report["joints"] == [] and warning(report) is None
    assert report["method"].startswith("not computed: the plant Bare has no mass_matrix, bias, gravity, K, J, F1, Fm")
    assert loop.simulate(loop.initial_state(), np.zeros((loop.grid.n_samples, 2))).ok

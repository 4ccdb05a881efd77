"""flexilc.analysis.feedback_design: motor-side PD gains placed for a stated bandwidth and damping."""

import re

import numpy as np
import pytest

from flexilc.analysis.feedback_design import designed, place
from flexilc.analysis.linearize import linearize_at_rest
from flexilc.errors import ConfigError
from flexilc.plant.planar import planar_chain
from flexilc.reference.septic import septic
from flexilc.sim import ClosedLoop, TimeGrid
from tests.helpers.cli import cli


def pair(bandwidth_hz, zeta):
    """The roots of s² + 2ζω s + ω², ω = 2π f."""
    return np.roots([1.0, 2 * zeta * 2 * np.pi * bandwidth_hz, (2 * np.pi * bandwidth_hz) ** 2])


@pytest.mark.parametrize("zeta", [0.3, 0.7, 1.0, 1.5])
def test_a_rigid_joint_gets_the_textbook_gains_and_exactly_the_stated_poles(zeta):
    m, G, J, F1, Fm, f = 2.0, 3.0, 0.5, 0.1, 0.2, 1.6
    omega = 2 * np.pi * f
    kp, kd, roots = place(m, G, np.inf, J, F1, Fm, omega, zeta)
    assert kp == pytest.approx((m + J) * omega**2 - G, rel=1e-12)
    assert kd == pytest.approx(2 * zeta * omega * (m + J) - F1 - Fm, rel=1e-12)
    # the closed loop (m + J) s² + (F1 + Fm + kd) s + G + kp of the rigid joint
    closed = np.sort_complex(np.roots([m + J, F1 + Fm + kd, G + kp]))
    assert roots.size == 2 and np.allclose(np.sort_complex(roots), closed, atol=1e-9)
    assert np.allclose(closed, np.sort_complex(pair(f, zeta)), atol=1e-6)


def test_an_elastic_joint_through_the_compiled_arm_has_the_stated_pair():
    """One elastic link (planar_chain, n = 1), gains from designed(): the closed loop linearised by the
    simulator's own right-hand side has the placed pair among its four poles, and all four are stable."""
    plant = planar_chain(1, m=[1.0], L=[0.5], lc=[0.25], I=[0.02], J=0.1, K=500.0, F1=0.01, Fm=0.02)
    q0 = np.array([0.3])
    law = designed(2.0, 0.7, plant, q0)
    loop = ClosedLoop(plant, law, septic([0.3], [0.8], 0.5), TimeGrid(dt=1e-3, T=0.5))
    poles = np.linalg.eigvals(linearize_at_rest(loop, q0)[0])
    for s in pair(2.0, 0.7):
        assert np.abs(poles - s).min() < 1e-6
    assert np.all(poles.real < 0)
    P_q, P_th, D_ref, D_q, D_th = law.gains[:, 0]
    assert P_q == D_q == 0 and P_th > 0 and D_ref == D_th > 0  # eq. 3's motor-side PD


def test_a_bandwidth_beyond_what_a_motor_pd_can_place_is_refused():
    """One link whose locked-rotor frequency is 12.4 Hz: 12 Hz is placed, at 13 Hz the other pair would be
    slower than the placed one (the loop's bandwidth would not be the stated one)."""
    plant = planar_chain(1, m=[1.0], L=[0.5], lc=[0.25], I=[0.02], J=0.1, K=500.0)
    designed(12.0, 0.7, plant, np.array([0.3]))
    with pytest.raises(ConfigError, match=r"feedback.bandwidth_hz = 13 Hz is too fast for a motor-side PD on joint 1: "
                                          r".* slower than the placed pair"):
        designed(13.0, 0.7, plant, np.array([0.3]))


@pytest.mark.parametrize("bandwidth_hz,damping,words", [(0.0, 0.7, "feedback.bandwidth_hz must be a number > 0 Hz, got 0.0"),
                                                         (float("nan"), 0.7, "feedback.bandwidth_hz"),
                                                         (2.0, -0.5, "feedback.damping must be a number > 0, got -0.5")])
def test_bad_design_values_are_refused(bandwidth_hz, damping, words):
    plant = planar_chain(1, m=[1.0], L=[0.5])
    with pytest.raises(ConfigError, match=re.escape(words)):
        designed(bandwidth_hz, damping, plant, np.array([0.3]))


@pytest.mark.parametrize("override,words", [
    ("feedback.bandwidth_hz=-2", "feedback.bandwidth_hz must be a number > 0 Hz, got -2.0"),
    ("feedback.damping=0", "feedback.damping must be a number > 0, got 0.0"),
])
@pytest.mark.e2e  # flexilc run through its entry point
def test_bad_design_values_exit_2_in_one_line(capsys, tmp_path, override, words):
    code, err = cli(capsys, "run", "feedback=designed", override, f"hydra.run.dir={tmp_path / 'r'}")
    lines = err.strip().splitlines()
    assert code == 2 and len(lines) == 1 and words in lines[0] and "Traceback" not in err, err

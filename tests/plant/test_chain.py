"""The elastic serial chain (planar and URDF) against Pinocchio, energy, and the plant registry."""

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

pin = pytest.importorskip("pinocchio", reason="the urdf extra (pip install -e '.[urdf]') is not installed")

from flexilc.errors import ConfigError  # noqa: E402
from flexilc.plant import ElasticChain, TwoLinkElastic  # noqa: E402
from flexilc.plant.chain import STACK_JOINTS  # noqa: E402
from flexilc.plant.planar import planar_chain  # noqa: E402
from flexilc.plant.urdf import chain_from_model, load_model, urdf_chain  # noqa: E402
from flexilc.reference.cosine import CosineReference  # noqa: E402
from flexilc.sim import ClosedLoop, TimeGrid  # noqa: E402
from flexilc.sim.feedback import LinearFeedback  # noqa: E402


def pinocchio_model(chain):
    """The same chain built joint by joint in Pinocchio (independent of flexilc's RNEA)."""
    model = pin.Model()
    parent = 0
    for i in range(chain.n_joints):
        placement = pin.SE3(chain.rotation[i], chain.translation[i])
        joint = pin.JointModelRevoluteUnaligned(*chain.axis[i])
        parent = model.addJoint(parent, joint, placement, f"j{i}")
        model.appendBodyToJoint(parent, pin.Inertia(chain.mass[i], chain.com[i], chain.inertia[i]), pin.SE3.Identity())
    model.gravity = pin.Motion(np.asarray(chain.g_world), np.zeros(3))
    return model


THREE_LINK = dict(n=3, m=[0.5, 0.7, 0.3], L=[1.0, 0.8, 0.5], lc=[0.6, 0.5, 0.25], I=[0.02, 0.01, 0.005])


@pytest.fixture(scope="module")
def ur5():
    return urdf_chain(J=[0.5, 0.5, 0.3, 0.05, 0.05, 0.05], K=[2e4, 2e4, 1e4, 3e3, 3e3, 3e3], robot="ur5")


@pytest.mark.parametrize("which", ["planar3", "ur5"])
def test_dynamics_agree_with_pinocchio_on_100_random_states(which, ur5, rng):
    chain = planar_chain(**THREE_LINK) if which == "planar3" else ur5
    model = pinocchio_model(chain) if which == "planar3" else load_model(robot="ur5")
    data = model.createData()
    n, K = chain.n_joints, np.asarray(chain.K)
    for _ in range(100):
        q, dq = rng.uniform(-np.pi, np.pi, n), rng.uniform(-3, 3, n)
        th, dth, u = q + rng.uniform(-0.02, 0.02, n), rng.uniform(-3, 3, n), rng.uniform(-20, 20, n)
        ddq, ddth = np.empty(n), np.empty(n)
        chain.accel(chain.kernel_params(), np.concatenate([q, dq, th, dth]), u, ddq, ddth)
        expected = pin.aba(model, data, q, dq, K * (th - q))
        assert np.max(np.abs(ddq - expected)) <= 1e-10 * max(1.0, np.abs(expected).max())
        np.testing.assert_allclose(chain.bias(q, dq), pin.rnea(model, data, q, dq, np.zeros(n)), rtol=0, atol=1e-10)
        np.testing.assert_allclose(ddth, (u - K * (th - q)) / np.asarray(chain.J), rtol=1e-12)
        M = pin.crba(model, data, q)
        np.testing.assert_allclose(chain.mass_matrix(q), np.triu(M) + np.triu(M, 1).T, rtol=0, atol=1e-10)


@pytest.mark.parametrize("which", ["planar3", "ur5"])
def test_energy_is_conserved_without_input_and_friction(which, ur5):
    chain = planar_chain(**THREE_LINK) if which == "planar3" else ur5
    n = chain.n_joints
    loop = ClosedLoop(chain, LinearFeedback(np.zeros((5, n)), "none"),
                      CosineReference(q0=(0.0,) * n, amplitude=(0.0,) * n, q_final=(0.0,) * n), TimeGrid(dt=1e-4, T=1.0))
    q0 = np.linspace(-1.0, 1.2, n)
    x0 = np.concatenate([q0, np.linspace(0.5, -0.5, n), q0 + 0.01, np.zeros(n)])
    res = loop.simulate(x0, np.zeros((loop.grid.n_samples, n)))
    assert res.ok
    E = chain.energy(res.x[::100])
    assert np.ptp(res.x[:, 0]) > 0.1, "the arm must move for the test to mean anything"
    assert np.max(np.abs(E - E[0])) / np.abs(E).max() < 1e-8


def random_chain(rng, n):
    """A chain with nothing aligned: random placement rotations and translations, unit axes in any
    direction, full inertia tensors (positive definite) and gravity along no axis."""
    rotation = np.array([pin.exp3(rng.normal(size=3)) for _ in range(n)])
    axis = rng.normal(size=(n, 3))
    axis /= np.linalg.norm(axis, axis=1, keepdims=True)
    A = rng.normal(size=(n, 3, 3)) * 0.1
    inertia = A @ A.transpose(0, 2, 1) + 0.01 * np.eye(3)
    return ElasticChain(rotation=rotation, translation=rng.uniform(-0.5, 0.5, (n, 3)), axis=axis,
                        mass=rng.uniform(0.5, 3.0, n), com=rng.uniform(-0.2, 0.2, (n, 3)), inertia=inertia,
                        g_world=np.array([1.0, -2.0, -9.5]), J=0.5, K=2e3, F1=0.3, Fm=0.1, name="random")


@pytest.mark.parametrize("which", ["planar3", "ur5", "random7", "random40"])
def test_link_accelerations_are_pinocchio_aba_to_1e_9(which, ur5, rng):
    """The kernel's ddq (CRBA + Cholesky in world coordinates) against pin.aba with the joint torque
    K(θ − q) − F1 dq (|θ − q| ≤ 0.02 rad): max abs difference ≤ 1e-9 rad/s² on 100 random states, here
    also for chains whose axes, placements and inertias are in general position, one longer than
    ``STACK_JOINTS`` (its work array on the heap)."""
    chain = {"planar3": lambda: planar_chain(**THREE_LINK), "ur5": lambda: ur5, "random7": lambda: random_chain(rng, 7),
             "random40": lambda: random_chain(rng, 40)}[which]()
    assert (chain.n_joints > STACK_JOINTS) == (which == "random40")
    model = load_model(robot="ur5") if which == "ur5" else pinocchio_model(chain)
    data = model.createData()
    n, K, F1 = chain.n_joints, np.asarray(chain.K), np.asarray(chain.F1)
    worst = 0.0
    for _ in range(100):
        q, dq = rng.uniform(-np.pi, np.pi, n), rng.uniform(-3, 3, n)
        th = q + rng.uniform(-0.02, 0.02, n)
        ddq, ddth = np.empty(n), np.empty(n)
        chain.accel(chain.kernel_params(), np.concatenate([q, dq, th, rng.uniform(-3, 3, n)]), np.zeros(n), ddq, ddth)
        worst = max(worst, np.abs(ddq - pin.aba(model, data, q, dq, K * (th - q) - F1 * dq)).max())
    assert worst <= 1e-9


@pytest.mark.parametrize("which", ["planar3", "ur5", "random7"])
def test_rigid_torque_of_all_samples_is_pinocchio_rnea_of_each(which, ur5, rng):
    """The feasibility check's batched link torque M(q) ddq + c + g (one compiled loop over the samples) against
    pin.rnea sample by sample, and against the chain's own mass_matrix @ ddq + bias (the planar arm's included:
    its NumPy terms are the general chain's)."""
    chain = {"planar3": lambda: planar_chain(**THREE_LINK), "ur5": lambda: ur5, "random7": lambda: random_chain(rng, 7)}[which]()
    model = load_model(robot="ur5") if which == "ur5" else pinocchio_model(chain)
    data, n = model.createData(), chain.n_joints
    q, dq, ddq = rng.uniform(-np.pi, np.pi, (40, n)), rng.uniform(-3, 3, (40, n)), rng.uniform(-10, 10, (40, n))
    tau = chain.rigid_torque(q, dq, ddq)
    assert tau.shape == (40, n)
    np.testing.assert_allclose(tau, [pin.rnea(model, data, *row) for row in zip(q, dq, ddq, strict=True)], rtol=0, atol=1e-9)
    per_sample = [chain.mass_matrix(q[j]) @ ddq[j] + chain.bias(q[j], dq[j]) for j in range(40)]
    np.testing.assert_allclose(tau, per_sample, rtol=1e-12, atol=1e-12)


def test_an_asymmetric_inertia_is_refused(rng):
    chain = random_chain(rng, 2)
    inertia = chain.inertia.copy()
    inertia[1, 0, 2] += 1e-3
    with pytest.raises(ConfigError, match="^plant random: inertias must be symmetric matrices$"):
        replace(chain, inertia=inertia)


def test_planar_chain_of_two_is_the_papers_arm(rng):
    paper, chain = TwoLinkElastic(), planar_chain(n=2, m=[0.5, 0.5], L=[1.0, 0.8], J=5.0, K=1000.0)
    for _ in range(100):
        x, u = rng.uniform(-3, 3, 8), rng.uniform(-50, 50, 2)
        a = [np.empty(2) for _ in range(4)]
        paper.accel(paper.kernel_params(), x, u, a[0], a[1])
        chain.accel(chain.kernel_params(), x, u, a[2], a[3])
        assert np.max(np.abs(a[0] - a[2])) <= 1e-12 * max(1.0, np.abs(a[0]).max())
        assert np.array_equal(a[1], a[3])
        assert chain.energy(x)[0] == pytest.approx(paper.energy(x)[0], rel=1e-13)
    scaled = chain.scaled({"m2": 1.2})
    assert scaled.mass.tolist() == pytest.approx([0.5, 0.6]) and chain.mass[1] == 0.5


def test_a_subset_of_joints_locks_the_others():
    model = load_model(robot="ur5")
    chain = chain_from_model(model, J=1.0, K=1e4, joints=["shoulder_lift_joint", "elbow_joint"], name="ur5")
    # the shoulder body is fixed to the world now; the wrists ride on the elbow's body
    moved = sum(model.inertias[i].mass for i in range(2, model.njoints))
    assert chain.n_joints == 2 and chain.mass.sum() == pytest.approx(moved, rel=1e-12)


def test_a_urdf_file_by_path_is_the_same_arm_as_by_name(ur5):
    import example_robot_data

    sub = "ur_description/urdf/ur5_robot.urdf"
    path = Path(example_robot_data.getModelPath(sub)) / sub
    by_path = urdf_chain(J=ur5.J, K=ur5.K, path=str(path))
    assert by_path.n_joints == 6
    np.testing.assert_array_equal(by_path.kernel_params(), ur5.kernel_params())


def test_a_urdf_is_read_once_per_version_of_its_file_and_each_caller_gets_its_own_model(tmp_path):
    import example_robot_data

    sub = "ur_description/urdf/ur5_robot.urdf"
    text = (Path(example_robot_data.getModelPath(sub)) / sub).read_text()
    path = tmp_path / "arm.urdf"
    path.write_text(text)
    first, again = load_model(path=str(path)), load_model(path=str(path))
    assert first == again and first is not again  # equal copies of one read
    first.inertias[2].mass = 99.0  # a caller's change stays its own
    assert load_model(path=str(path)).inertias[2].mass == again.inertias[2].mass != 99.0
    mass = again.inertias[2].mass
    path.write_text(text.replace(f'<mass value="{mass:g}"', f'<mass value="{2 * mass:g}"', 1))
    assert f'<mass value="{2 * mass:g}"' in path.read_text(), "the test must change the file"
    assert load_model(path=str(path)).inertias[2].mass == pytest.approx(2 * mass)  # the new file is read
    assert load_model(robot="ur5") == load_model(robot="ur5") and load_model(robot="ur5") is not load_model(robot="ur5")


@pytest.mark.parametrize("kwargs,named", [
    (dict(robot="ur5", joints=["elbo_joint"]), "elbo_joint"),
    (dict(robot="no_such_robot"), "no_such_robot"),
    (dict(path="/nonexistent/arm.urdf"), "/nonexistent/arm.urdf"),
    (dict(robot="ur5", path="x.urdf"), "exactly one"),
    (dict(robot="ur5", K=[1e4, -1.0, 1e4, 1e4, 1e4, 1e4]), "K\\[1\\]"),
])
def test_bad_urdf_settings_are_named(kwargs, named):
    args = dict(J=1.0, K=1e4) | kwargs
    with pytest.raises(ConfigError, match=named):
        urdf_chain(**args)


def test_friction_is_taken_as_an_array_a_list_or_one_number_and_defaults_to_none():
    """The Python API's F1 and Fm: a NumPy array (which has no truth value) as a list, one number for every joint,
    nothing for no friction; a wrong count is one ConfigError naming the key."""
    arm = planar_chain(**THREE_LINK, F1=np.array([0.1, 0.2, 0.3]), Fm=np.array([0.05]))
    assert arm.F1 == (0.1, 0.2, 0.3) and arm.Fm == (0.05, 0.05, 0.05)
    assert planar_chain(**THREE_LINK, F1=[0.1, 0.2, 0.3]).F1 == arm.F1
    assert replace(arm, F1=(), Fm=np.array([])).F1 == (0.0,) * 3 and replace(arm, Fm=()).Fm == (0.0,) * 3
    with pytest.raises(ConfigError, match=r"plant.F1 has 2 entries"):
        replace(arm, F1=np.array([0.1, 0.2]))


def test_urdf_arms_take_the_effort_limits_unless_given():
    """plant=urdf: u_max null is the URDF's effort limits of the kept joints (UR5: 150 N·m for the big three,
    28 N·m for the wrist), one number or one per kept joint overrides them, inf is no limit on a joint."""
    assert urdf_chain(J=0.5, K=2e4, robot="ur5").u_max == (150.0, 150.0, 150.0, 28.0, 28.0, 28.0)
    kept = urdf_chain(J=0.5, K=2e4, robot="ur5", joints=["shoulder_lift_joint", "wrist_1_joint"])
    assert kept.u_max == (150.0, 28.0) and kept.scaled({"m": 1.2}).u_max == (150.0, 28.0)
    assert urdf_chain(J=0.5, K=2e4, robot="ur5", u_max=[float("inf")]).u_max == (float("inf"),) * 6
    with pytest.raises(ConfigError, match=r"^plant.u_max has 2 entries but the arm has 6 joints: give one number or 6 "
                                          r"\(one per joint\), got \[100.0, 50.0\]$"):
        urdf_chain(J=0.5, K=2e4, robot="ur5", u_max=[100.0, 50.0])
    with pytest.raises(ConfigError, match=r"^plant.u_max\[1\] must be a positive number \(inf: no limit\), got -inf$"):
        planar_chain(2, m=1.0, L=1.0, u_max=[10.0, float("-inf")])


@pytest.mark.e2e
@pytest.mark.parametrize(("args", "line"), [
    (["plant.u_max=[30,30,30]"], "plant.u_max has 3 entries but the arm has 2 joints: give one number or 2 (one per "
                                 "joint), got [30.0, 30.0, 30.0]"),
    (["plant.u_max=[30,-5]"], "plant.u_max[1] must be a positive number (inf: no limit), got -5.0"),
    (["plant=urdf_ur5", "experiment=urdf_ur5", "plant.u_max=[0]"], "plant.u_max[0] must be a positive number "
                                                                    "(inf: no limit), got 0.0"),
])
def test_bad_limits_through_the_console_script_are_exit_2_and_one_line(tmp_path, args, line):
    import subprocess

    res = subprocess.run(["flexilc", "run", "trials=1", *args, f"hydra.run.dir={tmp_path / 'run'}"], capture_output=True,
                         text=True, timeout=300)
    assert res.returncode == 2 and res.stderr.strip().splitlines() == [f"flexilc: error: {line}"], res.stderr

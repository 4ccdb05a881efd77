import numpy as np

from flexilc.reference.cosine import CosineReference


def test_paper_reference_values_and_derivatives():
    ref = CosineReference()
    t = np.linspace(0, 3, 30001)
    qd, dqd, ddqd = ref.sample(t)
    np.testing.assert_allclose(qd[0], [-1.57, 2.967])
    np.testing.assert_allclose(qd[-1], [0.261, 0.8726])
    move = t < 2.5 - 1e-3
    h = t[1] - t[0]
    np.testing.assert_allclose(np.gradient(qd[:, 0], h)[move][1:-1], dqd[move, 0][1:-1], atol=1e-6)
    np.testing.assert_allclose(np.gradient(dqd[:, 1], h)[move][1:-1], ddqd[move, 1][1:-1], atol=1e-6)
    assert np.all(dqd[t > 2.5] == 0) and np.all(ddqd[t > 2.5] == 0)


def test_the_kink_at_t_end_is_kept():
    """1.26 * 2.5 = 3.15 != pi: small jumps at t_end, which MODEL.md keeps."""
    ref = CosineReference()
    before, after = ref.sample(np.array([2.5, 2.5 + 1e-9]))[0]
    assert 5e-4 < abs(before[0] - after[0]) < 2e-3

import numpy as np
import pytest
from scipy.sparse.linalg import svds

from flexilc.errors import ConfigError
from flexilc.learners import ErrorSignal, HigherOrderILC, ZeroPhaseLowPass
from flexilc.learners.higher_order import shift_lead


def errors_with(ddq=None, q=None, dq=None, N=5, n=2):
    out = np.zeros((3, N, n))
    for i, s in enumerate((q, dq, ddq)):
        if s is not None:
            out[i] = s
    return out


def test_third_order_update_is_eq7_by_hand():
    A = [[1.2, 1.2], [-0.15, -0.15], [-0.05, -0.05]]
    B = [[0.5, 0.4], [-0.1, -0.1], [0.03, 0.03]]
    law = HigherOrderILC(A=A, B=B, error=ErrorSignal())
    v = [np.full((5, 2), c) for c in (3.0, 2.0, 1.0)]       # v_k, v_{k-1}, v_{k-2}
    e = [errors_with(ddq=np.full((5, 2), c)) for c in (0.3, 0.2, 0.1)]
    out = law.next_input(v, e)
    expect_j1 = 1.2 * 3 - 0.15 * 2 - 0.05 * 1 + 0.5 * 0.3 - 0.1 * 0.2 + 0.03 * 0.1
    expect_j2 = 1.2 * 3 - 0.15 * 2 - 0.05 * 1 + 0.4 * 0.3 - 0.1 * 0.2 + 0.03 * 0.1
    np.testing.assert_allclose(out[:, 0], expect_j1)
    np.testing.assert_allclose(out[:, 1], expect_j2)
    assert law.order == 3
    np.testing.assert_allclose(law.eq9_residual, 0, atol=1e-15)


def test_missing_history_counts_as_zero():
    law = HigherOrderILC(A=[[1.2] * 2, [-0.15] * 2, [-0.05] * 2], B=[[0.5] * 2, [1.0] * 2, [1.0] * 2],
                         error=ErrorSignal())
    out = law.next_input([np.ones((5, 2))], [errors_with(ddq=np.full((5, 2), 2.0))])
    np.testing.assert_allclose(out, 1.2 + 0.5 * 2.0)


def test_error_signal_weights_and_lead():
    sig = ErrorSignal(w_q=2.0, w_dq=0.5, w_ddq=0.0)
    q = np.arange(10.0)[:, None] * np.ones((1, 2))
    e = errors_with(q=q, dq=np.ones((10, 2)), N=10)
    np.testing.assert_allclose(sig(e), 2 * q + 0.5)
    law = HigherOrderILC(A=[[1.0, 1.0]], B=[[1.0, 1.0]], error=sig, lead=3)
    eps = law.learning_error(e)
    np.testing.assert_allclose(eps[:7], (2 * q + 0.5)[3:])
    np.testing.assert_allclose(eps[7:], 0)
    np.testing.assert_allclose(shift_lead(q, 0), q)


def test_zero_phase_q_filter_passes_low_and_cuts_high_frequencies_without_lag():
    dt = 1e-3
    t = np.arange(6001) * dt
    Q = ZeroPhaseLowPass(cutoff_hz=2.0, order=2, dt=dt)
    low, high = np.sin(2 * np.pi * 0.3 * t), np.sin(2 * np.pi * 40 * t)
    out = Q(np.stack([low + high, low], axis=1))
    mid = slice(1000, 5000)
    np.testing.assert_allclose(out[mid, 1], low[mid], atol=2e-3)       # no phase lag at 0.3 Hz
    np.testing.assert_allclose(out[mid, 0], out[mid, 1], atol=2e-3)    # 40 Hz removed
    # the whole filter's gain is the one-pass gain squared: -6 dB at the cutoff
    assert Q.gain(np.array([2 * np.pi * 2.0]))[0] == pytest.approx(0.5, rel=1e-6)


def test_invalid_learners_are_rejected():
    with pytest.raises(ConfigError, match="same shape"):
        HigherOrderILC(A=[[1.0, 1.0]], B=[[1.0, 1.0], [0.0, 0.0]], error=ErrorSignal())
    with pytest.raises(ConfigError, match="lead"):
        HigherOrderILC(A=[[1.0, 1.0]], B=[[1.0, 1.0]], error=ErrorSignal(), lead=-1)
    with pytest.raises(ConfigError, match="weights"):
        ErrorSignal(0.0, 0.0, 0.0)
    with pytest.raises(ConfigError, match="cutoff"):
        ZeroPhaseLowPass(cutoff_hz=600.0, order=2, dt=1e-3)


@pytest.mark.parametrize("cutoff_hz", [0.4, 4.0, 40.0])
def test_every_q_filter_order_is_stable_and_never_amplifies(cutoff_hz):
    """Orders 1 … MAX_ORDER: poles inside the unit circle, |H|² ≤ 1 + 1e-9, bounded output over 30 s.
    (Order 6 at 0.4 Hz had a pole of modulus 1.0017 in (b, a) form: a silently wrong run.)"""
    from flexilc.learners.q_filter import MAX_ORDER
    dt = 1e-3
    x = np.random.default_rng(0).uniform(-1, 1, (30001, 1))
    for order in range(1, MAX_ORDER + 1):
        Q = ZeroPhaseLowPass(cutoff_hz=cutoff_hz, order=order, dt=dt)
        assert np.abs(Q.poles).max() < 1.0, order
        omega = np.linspace(0, np.pi / dt, 20001)
        assert Q.gain(omega).max() <= 1.0 + 1e-9, order
        y = Q(x)
        assert np.all(np.isfinite(y)) and np.abs(y).max() <= 1.5, (order, np.abs(y).max())
    with pytest.raises(ConfigError, match="order must be in 1"):
        ZeroPhaseLowPass(cutoff_hz=4.0, order=MAX_ORDER + 1, dt=dt)


def test_the_lifted_q_filter_does_not_amplify_at_the_edges():
    Q = ZeroPhaseLowPass(cutoff_hz=4.0, order=2, dt=1e-3)(np.eye(3001))
    # ‖Q‖₂ by Lanczos to machine precision (equal to np.linalg.norm(Q, 2) within 1e-15, 13x faster than the full SVD)
    (norm,) = svds(Q, k=1, tol=0, v0=np.ones(len(Q)), return_singular_vectors=False)
    assert norm < 1.001


def test_pd_q_first_with_a_sixth_order_q_filter_converges():
    from flexilc.experiment.experiment import Experiment
    h = Experiment.from_overrides("learner=pd_q_first", "learner.q_filter.order=6", "trials=10").run()
    peak = h.max_abs("e_q").max(axis=1)
    assert h.status == "complete" and peak[-1] < 0.05 * peak[0], peak


def test_the_compiled_update_is_numpys_sum_of_eq7_terms_to_the_last_bit(rng):
    """v_{k+1} = Σ (A_i v_i + B_i ε_i), added term by term onto zeros, as NumPy's expression gives it (signed
    zeros included: a negative gain on a zero error, past the lead's horizon)."""
    A, B = rng.standard_normal((3, 2)), -np.abs(rng.standard_normal((3, 2)))
    law = HigherOrderILC(A=A, B=B, error=ErrorSignal(w_q=1.0, w_dq=0.5, w_ddq=0.0), lead=40)
    vs = [rng.standard_normal((300, 2)) * 10.0 ** rng.uniform(-3, 3) for _ in range(3)]
    vs[0][:, 1] = 0.0
    eps = [law.learning_error(rng.standard_normal((3, 300, 2))) for _ in range(3)]
    expected = np.zeros((300, 2))
    for i in range(3):
        expected += A[i] * vs[i] + B[i] * eps[i]
    assert np.array_equal(law.update(vs, eps), expected) and np.array_equal(np.signbit(law.update(vs[:1], eps[:1])),
                                                                            np.signbit(A[0] * vs[0] + B[0] * eps[0] + 0.0))

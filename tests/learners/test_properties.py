"""Property-based tests (hypothesis) of the eq. 7 update and of config validation."""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from flexilc.errors import ConfigError
from flexilc.learners import ErrorSignal, HigherOrderILC, ZeroPhaseLowPass

N, n = 64, 2
finite = st.floats(-1e3, 1e3, allow_nan=False, allow_infinity=False)
signal = arrays(np.float64, (N, n), elements=finite)
errors = arrays(np.float64, (3, N, n), elements=finite)


@st.composite
def laws(draw, sum_to_one=False):
    p = draw(st.integers(1, 4))
    A = np.array(draw(st.lists(st.lists(st.floats(-2, 2), min_size=n, max_size=n), min_size=p, max_size=p)))
    if sum_to_one:
        A[-1] += 1.0 - A.sum(axis=0)
    B = np.array(draw(st.lists(st.lists(st.floats(-50, 50), min_size=n, max_size=n), min_size=p, max_size=p)))
    weights = draw(st.tuples(st.floats(0.1, 2), st.floats(0, 2), st.floats(0, 2)))
    q = draw(st.sampled_from([None, ZeroPhaseLowPass(40.0, 2, 1e-3)]))
    return HigherOrderILC(A=A, B=B, error=ErrorSignal(*weights), q_filter=q, lead=draw(st.integers(0, 10)))


@settings(max_examples=60, deadline=None)
@given(law=laws(), data=st.data(), a=st.floats(-3, 3), b=st.floats(-3, 3))
def test_the_update_is_linear_in_inputs_and_errors(law, data, a, b):
    p = law.order
    v1, v2 = [data.draw(st.lists(signal, min_size=p, max_size=p)) for _ in range(2)]
    e1, e2 = [data.draw(st.lists(errors, min_size=p, max_size=p)) for _ in range(2)]
    combined = law.next_input([a * x + b * y for x, y in zip(v1, v2, strict=True)],
                              [a * x + b * y for x, y in zip(e1, e2, strict=True)])
    expected = a * law.next_input(v1, e1) + b * law.next_input(v2, e2)
    np.testing.assert_allclose(combined, expected, rtol=1e-9, atol=1e-6)


@settings(max_examples=60, deadline=None)
@given(law=laws(sum_to_one=True), v=signal)
def test_a_zero_error_keeps_a_repeated_input_when_eq9_holds(law, v):
    """ΣA_i = 1: with v_k = … = v_{k−p+1} = v and no error, v_{k+1} = 𝒬v (= v without a filter)."""
    out = law.next_input([v] * law.order, [np.zeros((3, N, n))] * law.order)
    np.testing.assert_allclose(out, v if law.q_filter is None else law.q_filter(v), rtol=1e-9, atol=1e-7)


@settings(max_examples=40, deadline=None)
@given(law=laws(), data=st.data())
def test_only_the_last_p_trials_count_most_recent_first(law, data):
    p = law.order
    vs = data.draw(st.lists(signal, min_size=p + 2, max_size=p + 2))
    es = data.draw(st.lists(errors, min_size=p + 2, max_size=p + 2))
    full = law.next_input(vs, es)
    np.testing.assert_array_equal(full, law.next_input(vs[:p], es[:p]))
    by_hand = sum(law.A[i] * vs[i] + law.B[i] * law.learning_error(es[i]) for i in range(p))
    np.testing.assert_allclose(full, by_hand if law.q_filter is None else law.q_filter(by_hand), rtol=1e-9, atol=1e-6)


KEYS = ["trials", "seed", "sim.dt", "sim.T", "sim.q_bound", "learner.order", "learner.lead", "learner.gain",
        "learner.q_filter.order", "learner.q_filter.cutoff_hz", "scenario.noise.q", "feedback.k1", "plant.m1",
        "plant.K", "reference.omega", "scenario.delta", "learner.B", "lerner", "sim.memory_budget_gb", "output.progress"]
VALUES = st.one_of(st.integers(-10, 10**6).map(str), st.floats(allow_nan=True, allow_infinity=True).map(repr),
                   st.sampled_from(["abc", "[]", "[1,2,3]", "null", "[[1,2]]", "-0.0", "1e-12", "true", "{}"]))


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(overrides=st.lists(st.tuples(st.sampled_from(KEYS), VALUES), min_size=1, max_size=3))
def test_random_overrides_never_end_in_a_traceback(overrides):
    """Composing and building any override either works or raises one of the errors the CLI prints as one line."""
    from hydra.errors import HydraException
    from omegaconf.errors import OmegaConfBaseException

    from flexilc.cli.hydra_entry import one_line
    from flexilc.experiment.experiment import Experiment

    args = [f"{k}={v}" for k, v in overrides] + ["trials=1"] * (not any(k == "trials" for k, _ in overrides))
    try:
        Experiment.from_overrides(*args)
    except (ConfigError, HydraException, OmegaConfBaseException) as exc:
        assert "\n" not in one_line(exc) and one_line(exc)
    except Exception as exc:  # noqa: BLE001 - the property under test
        pytest.fail(f"{args}: {type(exc).__name__}: {exc}")

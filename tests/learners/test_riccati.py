"""The norm-optimal step by the Riccati recursion, against its closed form on the dense lifted matrices."""

import numpy as np
import pytest

from flexilc.learners.riccati import norm_optimal_step
from tests.helpers.lti import dense_G, lti_model


@pytest.mark.parametrize("w_e, w_dv", [((1.0, 1.0), (1e-2, 1e-2)), ((2.0, 0.5), (1e-4, 3e-3))])
def test_riccati_update_equals_the_closed_form(rng, w_e, w_dv):
    m = lti_model(rng)
    G = dense_G(m)
    We, Wv = np.diag(np.tile(w_e, 40)), np.diag(np.tile(w_dv, 40))
    e = rng.normal(size=(40, 2))
    closed = np.linalg.solve(G.T @ We @ G + Wv, G.T @ We @ e.ravel())
    np.testing.assert_allclose(norm_optimal_step(m, e, np.array(w_e), np.array(w_dv)).ravel(), closed, atol=1e-9)

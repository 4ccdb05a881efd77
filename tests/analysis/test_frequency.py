"""The frequency map's peak and band edges are refined off the grid."""

import numpy as np

from flexilc.analysis.frequency import channel_response, convergence_factor, frequency_map, q_gain
from flexilc.analysis.linearize import linearize_at_rest, link_response
from tests.helpers.experiments import setup_for


def test_peak_and_band_edges_do_not_depend_on_the_grid():
    s = setup_for("learner=first_order")
    loop, learner = s.nominal, s.learner
    q_start = loop.reference.sample(np.zeros(1))[0][0]
    coarse = frequency_map(loop, learner, {"start": q_start}, np.geomspace(0.05, np.pi / loop.grid.dt, 80), 2)["start"]
    fine_w = np.geomspace(3.0, 4.5, 20001)
    A, B = linearize_at_rest(loop, q_start)
    fine = convergence_factor(learner, channel_response(learner, link_response(A, B, fine_w), fine_w, loop.grid.dt),
                              q_gain(learner, fine_w))
    assert abs(coarse["max"] - fine.max()) < 1e-7 and abs(coarse["omega_at_max"] - fine_w[np.argmax(fine)]) < 1e-3
    (lo, hi), (lo2, _) = coarse["bands"]
    for edge in (hi, lo2):  # interior edges sit where the factor crosses 1
        w = np.array([edge])
        f = convergence_factor(learner, channel_response(learner, link_response(A, B, w), w, loop.grid.dt),
                               q_gain(learner, w))[0]
        assert abs(f - 1.0) < 1e-8

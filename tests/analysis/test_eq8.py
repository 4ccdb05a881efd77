import numpy as np
import pytest

from flexilc.analysis.eq8 import d_inv_e, eq8_sums
from tests.helpers.experiments import setup_for


def test_eq8_on_the_paper_laws_by_hand():
    """Acceleration channel: D⁻¹E has no ddq rows (R = 0), so S = Σ|A_i|.
    Rotor channel: S = Σ|A_i − B_i / J| with J = 5."""
    third = setup_for("learner=third_order")
    s3 = eq8_sums(third.nominal, third.learner)
    assert s3["value"] == pytest.approx(1.2 + 0.15 + 0.05) and not s3["holds"]
    assert s3["rotor_channel_value"] == pytest.approx(abs(1.2 - 0.5325 / 5) + abs(-0.15 + 0.05 / 5)
                                                      + abs(-0.05 - 0.0175 / 5))
    first = setup_for("learner=first_order")
    s1 = eq8_sums(first.nominal, first.learner)
    assert s1["value"] == pytest.approx(1.0) and not s1["holds"]
    assert s1["rotor_channel_value"] == pytest.approx(0.9) and s1["rotor_channel_holds"]


def test_d_inv_e_rows():
    s = setup_for()
    DinvE = d_inv_e(s.nominal, np.array([0.3, 1.0]))
    np.testing.assert_allclose(DinvE[:6], 0)
    np.testing.assert_allclose(DinvE[6:], np.eye(2) / 5.0)

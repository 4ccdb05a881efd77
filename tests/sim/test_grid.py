import pytest

from flexilc.errors import ConfigError
from flexilc.sim import TimeGrid


def test_default_grid_has_3001_samples_on_j_dt():
    g = TimeGrid()
    assert g.n_samples == 3001
    assert g.t[2500] == 2.5 and g.t[-1] == pytest.approx(3.0)


@pytest.mark.parametrize("dt,T,word", [(0.0, 3.0, "dt"), (-1e-3, 3.0, "dt"), (3.0, 3.0, "smaller"),
                                        (1e-3, -1.0, "T"), (0.7e-3, 1.0, "whole")])
def test_bad_grids_are_rejected(dt, T, word):
    with pytest.raises(ConfigError, match=word):
        TimeGrid(dt=dt, T=T)

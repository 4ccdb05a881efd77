import numpy as np
import pytest

from flexilc.experiment import Experiment


@pytest.fixture(scope="session")
def default_setup():
    """The default run, built through the real config files."""
    return Experiment.from_overrides()


def setup_for(*overrides):
    return Experiment.from_overrides(*overrides)


@pytest.fixture
def rng():
    return np.random.default_rng(1234)

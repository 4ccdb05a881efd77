import numpy as np
import pytest

from flexilc.config.build import build_run
from flexilc.config.compose import compose_config


@pytest.fixture(scope="session")
def default_setup():
    """The default run, built through the real config files."""
    return build_run(compose_config([]))


def setup_for(*overrides):
    return build_run(compose_config(list(overrides)))


@pytest.fixture
def rng():
    return np.random.default_rng(1234)

"""Fixtures shared by the test modules; helpers that are not fixtures live in tests/helpers."""

import numpy as np
import pytest

from flexilc.experiment.experiment import Experiment


@pytest.fixture(scope="session")
def default_setup():
    """The default run, built through the real config files."""
    return Experiment.from_overrides()


@pytest.fixture
def rng():
    """A seeded generator: the same random cases on every run."""
    return np.random.default_rng(1234)

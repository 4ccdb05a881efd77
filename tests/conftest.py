"""Fixtures shared by the test modules; helpers that are not fixtures live in tests/helpers."""

import numpy as np
import pytest

from flexilc.experiment.experiment import Experiment
from tests.helpers.groups import BENCH
from tests.helpers.kernels import warm_up

MODULE_MARKS = {"tests/apps/test_bench.py": (BENCH, pytest.mark.e2e)}
"""Marks given to every test of a module (path from the repository root) here rather than in the module:
``flexilc bench``'s tests, whose module fixture runs the whole command once (its start-up figures in child
processes), on one worker."""


def pytest_collection_modifyitems(config, items):
    """The tests of a module of :data:`MODULE_MARKS` get its marks. Long work first,
    so that no worker is left alone with it at the end: the xdist groups (one worker compiles their kernel and runs
    them, tests/helpers/groups.py), then the end-to-end tests (commands, child processes, sweeps, the browser), then the rest,
    each in collection order. pytest-xdist hands the tests out in this order."""
    for item in items:
        for mark in MODULE_MARKS.get(item.path.relative_to(config.rootpath).as_posix(), ()):
            item.add_marker(mark)
    items.sort(key=lambda item: 0 if item.get_closest_marker("xdist_group") else 1 if item.get_closest_marker("e2e") else 2)


WARM_UP_FROM = 100
"""Runs of at least this many tests (a tier, the suite) compile numba's kernels before the first test; a
smaller selection compiles what it uses."""


@pytest.hookimpl(tryfirst=True)
def pytest_collection_finish(session):
    """On a pytest-xdist worker, before it reports its collection (the first test is handed out once every worker
    has): compile its half of numba's kernels (:func:`tests.helpers.kernels.warm_up`)."""
    worker = getattr(session.config, "workerinput", None)
    if worker is not None and len(session.items) >= WARM_UP_FROM and not session.config.option.collectonly:
        warm_up(int(worker["workerid"].removeprefix("gw")), int(worker["workercount"]))


@pytest.fixture(scope="session")
def default_setup():
    """The default run, built through the real config files."""
    return Experiment.from_overrides()


@pytest.fixture
def rng():
    """A seeded generator: the same random cases on every run."""
    return np.random.default_rng(1234)

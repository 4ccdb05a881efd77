import sys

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


def cli(capsys, *args):
    """Run the console entry point ``flexilc args...`` in this process; (exit status, stderr)."""
    from flexilc.cli.app import main

    argv = sys.argv
    sys.argv = ["flexilc", *map(str, args)]
    try:
        main()
        code = 0
    except SystemExit as exc:
        code = exc.code or 0
    finally:
        sys.argv = argv
    return code, capsys.readouterr().err

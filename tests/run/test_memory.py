"""The memory budget checked before anything large is allocated."""

import pytest

from flexilc.errors import ConfigError
from flexilc.run.memory import GIB, budget_bytes, check_memory, machine_memory


def test_a_budget_beyond_the_machine_is_the_machines_memory():
    """sim.memory_budget_gb=1e6 on a machine of a few GiB: the budget is the machine's memory, so a run of
    sim.T=1e6 (a 7.45 GiB time grid alone) is refused with one line instead of allocating."""
    assert budget_bytes(1e6) == machine_memory()
    assert budget_bytes(0.5) == int(0.5 * GIB)
    assert budget_bytes(None) == machine_memory() // 2
    with pytest.raises(ConfigError, match="at most this machine's memory"):
        check_memory(1e6 / 1e-3 * 8 * 16, budget_bytes(1e6), "sim.T = 1e6 s", "shorten sim.T")


def test_a_budget_too_large_for_a_float_of_bytes_is_the_machines_memory():
    """5.6e306 GiB is inf bytes in floating point (the property test drew it): the machine's memory, not an
    OverflowError."""
    assert budget_bytes(5.6177910464447366e306) == machine_memory()

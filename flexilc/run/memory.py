"""Memory estimates checked before anything large is allocated (``sim.memory_budget_gb``)."""

from __future__ import annotations

import os

from flexilc.errors import ConfigError

#: Bytes per trial, sample and joint of a trial in memory: its history (q, dq, θ, dθ, ddq, u, v,
#: three errors) and the Parquet and Rerun copies made while writing it.
RUN_BYTES_PER_SAMPLE = 250
#: Trials a streaming run holds at once (the learner's past trials and the one being written),
#: counted generously; :meth:`flexilc.Experiment.run` holds every trial instead.
STREAMED_TRIALS = 8
GIB = 2.0**30


def machine_memory() -> int:
    """Physical memory of this machine, bytes."""
    return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")


def budget_bytes(budget_gb: float | None) -> int:
    """The budget: ``budget_gb`` GiB but at most the machine's memory (a budget beyond it would let an
    allocation the machine cannot hold through, to end in swapping or a MemoryError), or half the
    machine's memory when None."""
    if budget_gb is None:
        return machine_memory() // 2
    if not budget_gb > 0:
        raise ConfigError(f"sim.memory_budget_gb must be > 0 GiB (or null for half the machine), got {budget_gb}")
    return int(min(budget_gb * GIB, machine_memory()))  # in floats: a budget of 1e306 GiB is inf bytes


def check_memory(estimate: float, budget: int, what: str, change: str) -> None:
    """Refuse, with one line stating the estimate and what to change, an estimate above the budget."""
    if estimate > budget:
        raise ConfigError(f"{what} would need about {estimate / GIB:.3g} GiB of memory, above the budget of "
                          f"{budget / GIB:.3g} GiB (sim.memory_budget_gb, at most this machine's memory); {change}")


def run_estimate(trials: int, samples: int, joints: int) -> float:
    """Bytes a run of ``trials`` trials holds (see :data:`RUN_BYTES_PER_SAMPLE`)."""
    return float(trials) * samples * joints * RUN_BYTES_PER_SAMPLE


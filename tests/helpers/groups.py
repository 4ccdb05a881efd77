"""xdist groups: tests that share an expensive compiled kernel run on one pytest-xdist worker.

numba compiles a kernel the first time a process calls it and keeps it in the on-disk cache
(``__pycache__``); the other worker loads it from there only once it is saved. In a fresh clone both
workers would otherwise compile the same kernel side by side. ``tests/conftest.py`` sends the grouped
tests first, so one worker compiles the kernel and runs its group while the other runs the rest.
"""

import pytest

PAPER_ARM_JACOBIANS = pytest.mark.xdist_group("paper_arm_jacobians")
"""The RK4 step's Jacobians around the paper's two-link arm (``flexilc.sim.ltv``, about 45 s to compile on a
quiet core): every test that linearises a trial of the paper's arm (``flexilc analyze``, the model-based laws)."""

CHAIN_JACOBIANS = pytest.mark.xdist_group("chain_jacobians")
"""The same Jacobians around the elastic chain (``flexilc.plant.chain``, about 33 s to compile): ``flexilc analyze``
on a chain; grouped so that it starts first."""

BENCH = pytest.mark.xdist_group("bench")
"""``flexilc bench``'s tests: the module fixture of ``tests/apps/test_bench.py`` runs the whole command once (about
20 s: the table reference's kernel, the chain's, the C twin, the batch), for the tests that read what it printed,
on one worker instead of on both."""

"""numba's kernels compiled before the first test, each once, half on each pytest-xdist worker.

In a fresh clone numba's cache (``__pycache__`` beside each source) is empty and every kernel compiles
on first use, 1-30 CPU-s each, about 150 CPU-s in all (the two halves 75 and 78 s in one process). Left to
the tests, both workers compile the kernels every test needs at once (the two-link trial kernel, the
Q-filter's), and child processes started early (``flexilc run`` in the end-to-end tests, four at a time)
compile them again. ``tests/conftest.py`` runs :func:`warm_up` on each worker after its collection and before
it reports it: pytest-xdist hands out the first test only once every worker has reported, so every test, and
every child process, loads the kernels from the cache. With a warm cache each worker only loads them (about 1 s).
"""

import sys

import numpy as np

from flexilc.experiment.experiment import Experiment
from flexilc.learners import ZeroPhaseLowPass

SHORT = "sim.T=0.5"  # s: the kernels do not depend on the horizon


def run(*overrides):
    """A job: the experiment of ``overrides`` run in memory over :data:`SHORT`."""
    return " ".join(overrides), lambda: Experiment.from_overrides(*overrides, SHORT).run()


HALVES = (
    # the paper's arm (two-link kernel, cosine reference): the trial kernel, pd_q_first's Q-filter, the RK4 step's
    # Jacobians and norm_optimal's Riccati sweep, the constrained QP; the generic elastic chain's trial kernel (UR5)
    (run("learner=pd_q_first", "trials=2"), run("learner=norm_optimal", "trials=2"),
     run("experiment=limits_paper_arm", "trials=2"), run("experiment=urdf_ur5", "trials=1")),
    # the planar chain's kernel (cosine reference; its Jacobians by the gradient law, which needs no Riccati sweep),
    # the piecewise-polynomial references (septic) on the paper's arm and on the planar chain, the Q-filter's adjoint
    # (the lifted analysis)
    (run("plant=planar_chain", "trials=1"), run("plant=planar_chain", "learner=gradient", "trials=2"),
     run("reference=septic", "trials=1"), run("plant=planar_chain", "reference=septic", "trials=1"),
     ("the Q-filter's adjoint", lambda: ZeroPhaseLowPass(5.0, 2, 1e-3).adjoint(np.zeros((501, 2))))),
)
"""Per worker, the jobs (name, call) whose kernels it compiles; the halves share no expensive kernel."""


def warm_up(worker: int, workers: int) -> None:
    """Run the jobs of the halves ``h`` with ``h % workers == worker`` (all of them on a single worker).

    A job that fails (a config changed under the list, a broken build) prints one line and is skipped: its
    tests compile what they use, as without the warm-up, and report the failure themselves.
    """
    for half in HALVES[worker::workers]:
        for name, job in half:
            try:
                job()
            except Exception as exc:  # noqa: BLE001 - the tests report it; the warm-up only compiles
                print(f"kernel warm-up: {name}: {type(exc).__name__}: {exc}", file=sys.stderr)

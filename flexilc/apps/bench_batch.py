"""What a batch of runs costs against the same runs one after another (issue 19, ``flexilc bench``).

:func:`batch_cost` times :data:`SEEDS` runs of :data:`flexilc.apps.bench.RUN_COST` (seeds 0, 1, …) one after
another in this process and as one :class:`~flexilc.Batch`, alternately (so machine noise hits both alike),
and checks that the two give the same histories bit for bit.

Both timings start from the same memory: the memory the previous one freed is first handed back to the
system (glibc's ``malloc_trim``, :func:`flexilc.allocator.release_memory`), so each faults its 1.9 GB of histories in (about
a second of the 128 runs on a 2-core VM). Without it the second of the two reuses what the first freed,
and the comparison measures the allocator (each order showed 140 000 page faults against none).
"""

from __future__ import annotations

import hashlib
import time

import numpy as np

from flexilc.allocator import release_memory
from flexilc.run.history import TRIAL_ARRAYS

#: The runs of :func:`batch_cost`: seeds 0 … SEEDS − 1.
SEEDS = 128


def digest(history) -> str:
    """SHA-256 of every per-trial array of ``history`` (:data:`~flexilc.run.history.TRIAL_ARRAYS`), its outcome
    and keys: equal digests, equal histories bit for bit."""
    h = hashlib.sha256()
    for name in TRIAL_ARRAYS:
        a = np.ascontiguousarray(getattr(history, name))
        h.update(f"{name}{a.shape}{a.dtype}".encode())
        h.update(a.tobytes())
    h.update(repr((history.outcome, sorted(history.keys.items()))).encode())
    return h.hexdigest()


def batch_cost(overrides: list[str] | tuple = (), seeds: int = SEEDS, repeats: int = 3, workers: int | None = None) -> dict:
    """Medians over ``repeats`` rounds, each timing in turn:

    - ``one_by_one_s``: the ``seeds`` runs, ``Experiment.run()`` one after another, their histories kept (as
      the batch keeps them);
    - ``batch_s``: the same experiments as one ``Batch(workers=workers).run()`` (threads, one per core), and
      ``batch_ratio`` = batch / one by one (median of the rounds' ratios);
    - ``batch_trial_ms``: the batch's wall time per trial (seeds × trials), against ``trial_ms``, one trial
      of the kernel alone (v = 0, median of 30 calls per round) and ``run_trial_ms``, one by one per trial;
    - ``batch_equal``: whether every history of the batch equals its run alone, every round (:func:`digest`).
    """
    from flexilc.apps.bench import RUN_COST
    from flexilc.config.compose import compose_config
    from flexilc.experiment.batch import Batch

    batch = Batch.from_config(compose_config([*RUN_COST, *overrides]), range(seeds), workers)
    exps = batch.experiments
    loop = exps[0].loop
    x0, v = loop.initial_state(exps[0].scenario.delta), np.zeros((loop.grid.n_samples, loop.n_joints))
    Batch(exps[:2 * batch.workers], batch.workers).run()  # compiled (or loaded) before the timing
    alone, together, kernel, ratios, equal = [], [], [], [], True
    for _ in range(repeats):
        release_memory()
        t0 = time.perf_counter()
        histories = [exp.run() for exp in exps]  # kept, as the batch keeps them
        alone.append(time.perf_counter() - t0)
        digests = [digest(h) for h in histories]
        del histories
        release_memory()
        t0 = time.perf_counter()
        histories = batch.run()
        together.append(time.perf_counter() - t0)
        equal = equal and [digest(h) for h in histories] == digests
        del histories
        ratios.append(together[-1] / alone[-1])
        calls = []
        for _ in range(30):
            t0 = time.perf_counter()
            loop.simulate(x0, v)
            calls.append(time.perf_counter() - t0)
        kernel.append(float(np.median(calls)))
    trials = seeds * exps[0].trials
    return {"batch_config": " ".join([*RUN_COST, *overrides]), "batch_runs": seeds, "batch_workers": batch.workers,
            "batch_repeats": repeats, "one_by_one_s": round(float(np.median(alone)), 3),
            "batch_s": round(float(np.median(together)), 3), "batch_ratio": round(float(np.median(ratios)), 3),
            "batch_trial_ms": round(1e3 * float(np.median(together)) / trials, 4),
            "run_trial_ms": round(1e3 * float(np.median(alone)) / trials, 4),
            "trial_ms": round(1e3 * float(np.median(kernel)), 4), "batch_equal": equal}

"""Many experiments as one batch, spread over the cores::

    from flexilc import Batch, Experiment
    histories = Batch.from_overrides("learner=pd_q_first", "scenario=disturbance", seeds=range(128)).run()
    mixed = Batch([Experiment.from_overrides(f"learner={name}") for name in ("first_order", "norm_optimal")]).run()

Each history is, bit for bit, the one :meth:`Experiment.run <flexilc.experiment.experiment.Experiment.run>`
returns when the experiments run one after another in this process (``tests/experiment/test_batch.py``
compares every array).

How: a pool of threads in this process, each running one experiment's whole driver loop
(:func:`flexilc.run.driver.iterate_trials`, the one loop, unchanged), while every compiled function releases
the GIL (:data:`flexilc.jit.DEFAULTS`): the RK4 trial, the error pass, the Q-filter and eq. 7's sum, and
NumPy's noise draws and array arithmetic, which release it too. Only the driver's and the learner's Python
between those calls holds it. Profiled on 30 trials of pd_q_first/disturbance (16 runs), the compiled and
NumPy calls are about 86 % of a run (kernel 62 %, noise 12 %, Q-filter 6 %, error pass 4 %), so on two
cores the threads are bounded by the cores, not by the GIL. The alternatives, on the same run:

* a batched compiled trial (``prange`` over the batch, or a batch-innermost layout) with the learner
  updates and the noise left serial parallelises the kernel's 62 % only: 0.38 + 0.62 / 2 = 0.69 of the
  one-by-one time at best on 2 cores; to do better every learner (eq. 7, norm-optimal, gradient, the
  constrained QP) would need a batched update and the driver a second, batched loop;
* warm worker processes (as ``hydra/launcher=flexilc`` runs jobs) must send each history back: a 30-trial
  history is 14.6 MB and takes 20 ms to pickle, against 60-90 ms for the run, on top of the pool's start.

The threads keep the one driver loop and every learner as they are, and results bit for bit: the compiled
code is the same (``nogil`` changes only the call's wrapper), no fastmath, no parallel reduction.

A learner that may keep state between trials (a model-based law's linearisation, its QP's warm start,
``note``: any learner that is not a frozen dataclass) is shared with care: experiments holding the same
such learner object run one after another on one thread, in the batch's order, as they would alone;
experiments with frozen learners (eq. 7's :class:`~flexilc.learners.HigherOrderILC`) or learners of their
own run in parallel.
"""

from __future__ import annotations

import copy
import dataclasses
import os
import queue
import threading
from collections.abc import Callable, Iterable
from concurrent.futures import ThreadPoolExecutor

from flexilc.errors import ConfigError
from flexilc.run.driver import blank_run
from flexilc.run.history import History
from flexilc.run.memory import budget_bytes, check_memory, run_estimate


def available_cores() -> int:
    """The cores this process may run on (its CPU affinity where the system tells it, else the machine's)."""
    if hasattr(os, "sched_getaffinity"):
        return len(os.sched_getaffinity(0))
    return os.cpu_count() or 1


def stateless(learner) -> bool:
    """Whether ``learner`` keeps nothing from one call to the next: a frozen dataclass."""
    return dataclasses.is_dataclass(learner) and learner.__dataclass_params__.frozen


class Batch:
    """Experiments run together on ``workers`` threads, each history equal to the experiment's own run.

    Parameters
    ----------
    experiments : iterable of Experiment
        The runs, any plants, learners and scenarios; an experiment may appear more than once.
    workers : int or None
        Threads, ≥ 1; None: one per available core (:func:`available_cores`). With one worker (or one
        experiment) the runs are one after another in the calling thread.
    """

    def __init__(self, experiments: Iterable, workers: int | None = None):
        self.experiments = tuple(experiments)
        if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 1):
            raise ConfigError(f"Batch workers must be a whole number ≥ 1 (or None for one per core), got {workers!r}")
        self.workers = available_cores() if workers is None else workers

    @classmethod
    def from_config(cls, cfg, seeds: Iterable[int], workers: int | None = None, cache=None) -> Batch:
        """The experiment of the composed run config ``cfg`` once per noise seed in ``seeds``, each built
        from its own copy of ``cfg`` (its ``seed`` set; the copy is the experiment's ``config``) with one
        :class:`~flexilc.config.build.BuildCache` (``cache``, or a new one), so the plant, the loops and
        their checks are built once."""
        from flexilc.config.build import BuildCache
        from flexilc.experiment.experiment import Experiment

        cache = BuildCache() if cache is None else cache
        experiments = []
        for seed in seeds:
            job = copy.deepcopy(cfg)
            job.seed = seed
            experiments.append(Experiment.from_config(job, cache))
        return cls(experiments, workers)

    @classmethod
    def from_overrides(cls, *overrides: str, seeds: Iterable[int], workers: int | None = None) -> Batch:
        """:meth:`from_config` of the config Hydra composes from ``overrides``, as ``flexilc run`` would."""
        from flexilc.config.compose import compose_config

        return cls.from_config(compose_config(list(overrides)), seeds, workers)

    def __len__(self) -> int:
        return len(self.experiments)

    def lanes(self) -> list[list[int]]:
        """The experiments' indices in the groups that run one after another on one thread, each group in
        the batch's order: the experiments sharing a learner that may keep state (not :func:`stateless`)
        form one group, every other experiment one of its own."""
        lanes: list[list[int]] = []
        shared: dict[int, list[int]] = {}
        for i, exp in enumerate(self.experiments):
            if stateless(exp.learner):
                lanes.append([i])
            elif id(exp.learner) in shared:
                shared[id(exp.learner)].append(i)
            else:
                shared[id(exp.learner)] = [i]
                lanes.append(shared[id(exp.learner)])
        return lanes

    def check_memory(self) -> None:
        """Refuse, with one line, a batch whose histories together exceed the smallest memory budget of its
        experiments (``sim.memory_budget_gb``; each run's own check is :meth:`Experiment.run`'s)."""
        if not self.experiments:
            return
        estimate = sum(run_estimate(e.trials, e.loop.grid.n_samples, e.loop.n_joints) for e in self.experiments)
        budget = min(budget_bytes(e.memory_budget_gb) for e in self.experiments)
        check_memory(estimate, budget, f"the histories of a batch of {len(self)} runs held in memory",
                     "run fewer experiments per batch, or fewer trials")

    def run(self, on_run: Callable[[int, History], None] | None = None,
            should_stop: Callable[[], bool] | None = None) -> list[History]:
        """Run every experiment (:meth:`Experiment.run`); returns their histories in the batch's order.

        Parameters
        ----------
        on_run : callable, optional
            ``on_run(i, history)``, called in the calling thread as experiment i (0-based) finishes, in
            the order they finish.
        should_stop : callable, optional
            Asked before each trial of every run (from the worker threads); when it returns True the
            running experiments end ``interrupted`` there and the rest end before their first trial.

        Raises
        ------
        ConfigError
            If the histories would exceed the memory budget (:meth:`check_memory`).
        Exception
            The first error an experiment raised (not a divergence, which is a history's outcome); the
            other runs stop before their next trial.
        """
        self.check_memory()
        lanes = self.lanes()
        histories: list[History | None] = [None] * len(self)
        if min(self.workers, len(lanes)) <= 1:
            for i, exp in enumerate(self.experiments):
                histories[i] = exp.run(should_stop=should_stop)
                if on_run is not None:
                    on_run(i, histories[i])
            return histories
        # every history's block allocated here, from this thread's memory, which the runs one after another reuse
        # (worker threads allocate from arenas of their own that glibc returns to the system, to fault in again)
        blanks = [blank_run(e.loop, e.trials) for e in self.experiments]
        failed = threading.Event()

        def stop() -> bool:
            return failed.is_set() or (should_stop is not None and should_stop())

        finished: queue.Queue = queue.Queue()

        def run_lane(lane: list[int]) -> None:
            for i in lane:
                if failed.is_set():
                    return
                try:
                    histories[i] = self.experiments[i].run(should_stop=stop, out=blanks[i])
                    blanks[i] = None
                except BaseException as exc:  # handed to the calling thread, which raises it
                    failed.set()
                    finished.put((i, exc))
                    return
                finished.put((i, None))

        with ThreadPoolExecutor(min(self.workers, len(lanes)), thread_name_prefix="flexilc-batch") as pool:
            for lane in lanes:
                pool.submit(run_lane, lane)
            try:
                for _ in range(len(self)):
                    i, exc = finished.get()
                    if exc is not None:
                        raise exc
                    if on_run is not None:
                        on_run(i, histories[i])
            except BaseException:
                failed.set()  # the other runs end before their next trial; the pool waits for them
                raise
        return histories

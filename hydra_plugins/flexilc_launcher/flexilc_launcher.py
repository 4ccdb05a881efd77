"""``hydra/launcher=flexilc``: a sweep's jobs in warm worker processes on this machine, without Hydra's per-job floor.

Hydra's basic launcher composes every job's config from scratch (about 80 ms a job) and runs the jobs one
after another; the joblib launcher composes them in the launching process and ships each config and the
task function with every job to a worker. This launcher starts ``n_jobs`` workers once per batch, forked
from a fork server that has the numeric core loaded (multiprocessing's ``forkserver``: the launching
process itself holds threads, Rerun's among them, that make a plain ``fork`` hang now and then), and
hands each the sweep's state once (Hydra's singletons, the context, the task, the master config, as
the joblib launcher does per job). Each worker composes a config
once per distinct set of config-group choices (``learner=…``, additions, ``hydra.*`` keys) and turns it
into each job's config by applying the job's plain values in place, as the flexilc sweeper checks them
(:class:`hydra_plugins.flexilc_sweeper.flexilc_sweeper.JobComposer`). The job's ``hydra`` node is then
what Hydra's composition gives it (``hydra.overrides.task``, ``hydra.job.override_dirname``, the job's
number), and Hydra's own ``run_job`` runs the task: the job folder, its ``.hydra/`` snapshot and
every file the task writes are those of the basic launcher, apart from timestamps, wall times and
random ids. The numeric core and the compiled kernels stay loaded in a worker from job to job.

No scheduler of its own: it runs on the cores of one machine (Slurm and Ray launchers scale out).
A SIGINT or SIGTERM stops the sweep as it stops the basic launcher's: the launching process passes it to
the workers, whose current jobs end after their current trial and whose later jobs stop before their first
(each run.json says ``interrupted``, :class:`flexilc.cli.signals.StopRequest`); a second signal stops at once.
Where ``forkserver`` is not available (Windows), or for ``n_jobs: 1`` or a single job, the jobs run one
by one in the launching process. Its config node is conf/hydra/launcher/flexilc.yaml.
"""

from __future__ import annotations

import multiprocessing
import os
import signal
from collections.abc import Sequence
from pathlib import Path

from hydra.core.singleton import Singleton
from hydra.core.utils import JobReturn, configure_log, run_job, setup_globals
from hydra.plugins.launcher import Launcher
from hydra.types import HydraContext, TaskFunction
from omegaconf import DictConfig, open_dict, read_write
from omegaconf.basecontainer import BaseContainer

from hydra_plugins.flexilc_sweeper.flexilc_sweeper import JobComposer


class FlexilcLauncher(Launcher):
    """Runs each batch of a sweep on ``n_jobs`` worker processes (``-1``: one per core, ``os.cpu_count()``)."""

    def __init__(self, n_jobs: int = -1) -> None:
        super().__init__()
        if not (n_jobs == -1 or n_jobs >= 1):
            raise ValueError(f"hydra.launcher.n_jobs must be -1 (one per core) or ≥ 1, got {n_jobs}")
        self.n_jobs = n_jobs
        self._composer: JobComposer | None = None  # made on the first job this process runs (Launcher.run)
        self.config: DictConfig | None = None
        self.task_function: TaskFunction | None = None
        self.hydra_context: HydraContext | None = None

    def setup(self, *, hydra_context: HydraContext, task_function: TaskFunction, config: DictConfig) -> None:
        self.config, self.hydra_context, self.task_function = config, hydra_context, task_function
        self._composer = None  # a new sweep's master config: compose afresh

    def launch(self, job_overrides: Sequence[Sequence[str]], initial_job_idx: int) -> Sequence[JobReturn]:
        setup_globals()
        configure_log(self.config.hydra.hydra_logging, self.config.hydra.verbose)
        Path(str(self.config.hydra.sweep.dir)).mkdir(parents=True, exist_ok=True)
        jobs = [(initial_job_idx + i, list(o)) for i, o in enumerate(job_overrides)]
        workers = min(os.cpu_count() or 1, len(jobs)) if self.n_jobs == -1 else min(self.n_jobs, len(jobs))
        global _LAUNCHER
        if workers <= 1 or "forkserver" not in multiprocessing.get_all_start_methods():
            _LAUNCHER = self
            try:
                returns = [_run(job) for job in jobs]
            finally:
                _LAUNCHER = None
        else:
            context = multiprocessing.get_context("forkserver")
            context.set_forkserver_preload(PRELOAD)
            # Hydra's singletons but the resolvers, which are functions of this process: the worker registers its own
            state = (Singleton.get_state()["instances"], self.hydra_context, self.task_function, self.config)
            with context.Pool(workers, initializer=_worker, initargs=state) as pool, _ForwardSignals(pool):
                returns = pool.map(_run, jobs, chunksize=1)
        configure_log(self.config.hydra.hydra_logging, self.config.hydra.verbose)
        return returns

    def run(self, idx: int, overrides: list[str]) -> JobReturn:
        """Job ``idx`` with ``overrides``, in this process, through Hydra's ``run_job``."""
        if self._composer is None:  # one per process: a worker composes what it needs, once per choice set
            self._composer = JobComposer(self.hydra_context.config_loader, self.config, keep_hydra=True)
        cfg, parsed = self._composer.job(overrides)
        app = [o for o in parsed if not o.is_hydra_override()]
        dirname = cfg.hydra.job.config.override_dirname
        with read_write(cfg.hydra), open_dict(cfg.hydra):  # what composing this job's overrides sets (ConfigLoaderImpl);
            # run_job leaves the hydra node read-only
            cfg.hydra.overrides.task = [o.input_line for o in app]
            cfg.hydra.job.override_dirname = _overrides_dirname(app, dirname)
            cfg.hydra.job.id = idx
            cfg.hydra.job.num = idx
        return run_job(hydra_context=self.hydra_context, task_function=self.task_function, config=cfg,
                       job_dir_key="hydra.sweep.dir", job_subdir_key="hydra.sweep.subdir")


def _overrides_dirname(overrides, dirname) -> str:
    """Hydra's ``hydra.job.override_dirname`` of ``overrides`` with the ``override_dirname`` settings ``dirname``."""
    from hydra._internal.config_loader_impl import get_overrides_dirname

    return get_overrides_dirname(overrides=overrides, kv_sep=dirname.kv_sep, item_sep=dirname.item_sep,
                                 exclude_keys=dirname.exclude_keys)


#: The launcher whose jobs this process runs (the launching process's own, or a worker's copy).
_LAUNCHER: FlexilcLauncher | None = None


def _run(job: tuple[int, list[str]]) -> JobReturn:
    idx, overrides = job
    return _LAUNCHER.run(idx, overrides)


#: Modules every job imports, loaded once in the fork server that the workers are forked from.
PRELOAD = ["flexilc.cli.run_job", "flexilc.experiment.experiment", "flexilc.config.build", "flexilc.io.parquet"]


def _worker(instances, hydra_context, task_function, config) -> None:
    """A worker's start: Hydra's and flexilc's process state (the config store, job runtime, resolvers)
    and this batch's launcher, as the joblib launcher restores them in its workers; and a SIGINT or
    SIGTERM between two jobs is a stop request for the jobs to come, as one during a job is
    (:class:`flexilc.cli.signals.StopRequest` holds it for the process)."""
    from flexilc.cli.signals import StopRequest
    from flexilc.config.schema import register

    global _LAUNCHER
    setup_globals()  # Hydra's resolvers, then flexilc's, beside the launching process's singletons
    Singleton.set_state({"instances": instances, "omegaconf_resolvers": BaseContainer._resolvers})
    register()
    _LAUNCHER = FlexilcLauncher()
    _LAUNCHER.setup(hydra_context=hydra_context, task_function=task_function, config=config)

    def request(signum, frame):
        StopRequest.signal = signum

    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, request)


class _ForwardSignals:
    """While the pool runs: the first SIGINT or SIGTERM of the launching process goes on to every worker
    (a terminal's Ctrl-C reaches them already; a ``kill`` of the launching process does not); a second
    one acts at once (Python's default: the pool is terminated)."""

    def __init__(self, pool):
        self.pool, self._old = pool, {}

    def _forward(self, signum, frame):
        for sig, old in self._old.items():
            signal.signal(sig, old)
        for worker in self.pool._pool:  # multiprocessing's list of the pool's processes
            if worker.is_alive():
                os.kill(worker.pid, signum)

    def __enter__(self):
        for sig in (signal.SIGINT, signal.SIGTERM):
            self._old[sig] = signal.signal(sig, self._forward)
        return self

    def __exit__(self, *exc):
        for sig, old in self._old.items():
            signal.signal(sig, old)

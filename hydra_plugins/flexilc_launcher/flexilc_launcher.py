"""``hydra/launcher=flexilc``: a sweep's jobs in warm worker processes on this machine, without Hydra's per-job floor.

Hydra's basic launcher composes every job's config from scratch (about 80 ms a job) and runs the jobs one
after another through Hydra's ``run_job``, which copies the config three times and dumps three YAML
files (another 0.1 s a job); the joblib launcher composes them in the launching process and ships each
config and the task function with every job to a worker. This launcher starts ``n_jobs`` workers once per
sweep, forked from a fork server that has the numeric core loaded (multiprocessing's ``forkserver``: the
launching process itself holds threads that make a plain ``fork`` unsafe), and hands each the sweep's
state once (Hydra's singletons, the context, the task, the master config, as the joblib launcher does
per job); then each job is two small messages, its number and overrides to a free worker and its
:class:`JobReturn` back. A worker composes a config once per distinct set of config-group choices and
turns it into each job's config in place, then runs the job as ``run_job`` would, writing the same
``.hydra/`` files from text kept per set of choices (:class:`hydra_plugins.flexilc_launcher._job.JobRunner`):
the job folder and every file the task writes are those of the basic launcher, apart from timestamps,
wall times and random ids. The numeric core and the compiled kernels stay loaded from job to job.

The flexilc sweeper hands its check of every job to the launcher (:meth:`FlexilcLauncher.check_jobs`): the
workers check the jobs side by side and keep what they composed, and the sweep fails before any job runs,
naming the first bad job, as with the sweeper's own check. The workers last until every checked job has
run (or the sweep fails).

No scheduler of its own: it runs on the cores of one machine (Slurm and Ray launchers scale out).
A SIGINT or SIGTERM stops the sweep as it stops the basic launcher's: the launching process passes it to
the workers, whose current jobs end after their current trial and whose later jobs stop before their first
(each run.json says ``interrupted``, :class:`flexilc.cli.signals.StopRequest`); a second signal kills the
workers and acts on the launching process at once. Where ``forkserver`` is not available (Windows), or
for ``n_jobs: 1`` or a single job, the jobs run one by one in the launching process. Its config node is
conf/hydra/launcher/flexilc.yaml.
"""

from __future__ import annotations

import multiprocessing
import os
import pickle
import signal
import threading
from collections import deque
from collections.abc import Sequence
from multiprocessing.connection import wait
from pathlib import Path

from hydra.core.singleton import Singleton
from hydra.core.utils import JobReturn, JobStatus, configure_log, setup_globals
from hydra.errors import HydraException
from hydra.plugins.launcher import Launcher
from hydra.types import HydraContext, TaskFunction
from omegaconf import DictConfig, OmegaConf
from omegaconf.basecontainer import BaseContainer

from hydra_plugins.flexilc_launcher._job import JobRunner

#: Modules every job imports, loaded once in the fork server that the workers are forked from; the last two
#: are what numba imports at a process's first compiled call (its BLAS check loads scipy.linalg), about
#: 0.5 s of each worker's first job otherwise. ``__main__`` (multiprocessing's own default, which a preload list
#: replaces): the launching script (the ``flexilc`` command), which each worker otherwise runs again as
#: ``__mp_main__`` when it starts. CPython honours it from 3.13.8 and 3.14.1 on (gh-126631); before, the fork
#: server never loads it, and each worker runs the script itself (the ``flexilc`` command: 0.03 s, its imports
#: being loaded by then).
PRELOAD = ["__main__", "hydra_plugins.flexilc_launcher.flexilc_launcher", "flexilc.cli.run_job", "flexilc.experiment.experiment",
           "flexilc.config.build", "flexilc.io.parquet", "scipy.linalg", "numba.np.arraymath"]
#: Loaded as well for a sweep that writes Rerun recordings (:func:`writes_rerun`): Rerun's SDK, and pandas, which
#: pyarrow imports at a process's first ``pa.array`` (every Rerun log call converts through it): about 1 s of each
#: worker's first job otherwise, and nothing a sweep without recordings needs.
PRELOAD_RERUN = ["flexilc.io.rerun_log", "pandas"]

#: A job for a worker: its number and its overrides.
Job = tuple[int, list[str]]


class FlexilcLauncher(Launcher):
    """Runs the jobs of a sweep on ``n_jobs`` worker processes (``-1``: one per core, ``os.cpu_count()``)."""

    def __init__(self, n_jobs: int = -1) -> None:
        super().__init__()
        if not (n_jobs == -1 or n_jobs >= 1):
            raise ValueError(f"hydra.launcher.n_jobs must be -1 (one per core) or ≥ 1, got {n_jobs}")
        self.n_jobs = n_jobs
        self.config: DictConfig | None = None
        self.task_function: TaskFunction | None = None
        self.hydra_context: HydraContext | None = None
        self._runs: _Workers | _InProcess | None = None  # where the jobs run, from the check to the last checked job
        self._checked = 0  # jobs that check_jobs checked: the workers stay until the last of them has run

    def setup(self, *, hydra_context: HydraContext, task_function: TaskFunction, config: DictConfig) -> None:
        self.close()
        self.config, self.hydra_context, self.task_function = config, hydra_context, task_function

    def _open(self, jobs: list[Job]) -> _Workers | _InProcess:
        if self._runs is None:
            n = len(jobs)
            workers = min(os.cpu_count() or 1, n) if self.n_jobs == -1 else min(self.n_jobs, n)
            runner = JobRunner(self.hydra_context, self.task_function, self.config)
            if workers <= 1 or "forkserver" not in multiprocessing.get_all_start_methods():
                self._runs = _InProcess(runner)
            else:
                # Hydra's singletons but the resolvers, which are functions of this process: the worker registers its own
                state = (Singleton.get_state()["instances"], self.hydra_context, self.task_function, self.config)
                overrides = [o for _, o in jobs]
                preload = PRELOAD + (PRELOAD_RERUN if writes_rerun(self.config, runner, overrides) else [])
                self._runs = _Workers(workers, state, runner, overrides, preload)
        return self._runs

    def close(self) -> None:
        """End the workers (their current jobs first); the next jobs start new ones."""
        runs, self._runs, self._checked = self._runs, None, 0
        if runs is not None:
            runs.close()

    def check_jobs(self, jobs: Sequence[Sequence[str]]) -> None:
        """flexilc's check of every job of the sweep (numbered from 0), before the first runs, on the workers
        that will run them (:meth:`JobRunner.check <hydra_plugins.flexilc_launcher._job.JobRunner.check>`).

        Raises the ConfigError of the first bad job with its number and overrides; a composition error as is; the
        ConfigError of :func:`flexilc.experiment.sinks.check_sweep_disk` when the jobs' outputs together would not fit.
        """
        from flexilc.errors import ConfigError
        from flexilc.experiment.sinks import check_sweep_disk

        numbered = [(num, list(o)) for num, o in enumerate(jobs)]
        checked, failed = self._map("check", numbered)
        if failed is not None:
            self.close()
            num, exc = failed
            if isinstance(exc, ConfigError):
                raise ConfigError(f"job {num} ({' '.join(jobs[num])}): {exc}") from None
            raise exc
        try:  # the jobs' outputs together against the sweep directory's free space
            check_sweep_disk([checked[num][1] for num, _ in numbered], str(self.config.hydra.sweep.dir))
        except ConfigError:
            self.close()
            raise
        self._checked = len(jobs)

    def launch(self, job_overrides: Sequence[Sequence[str]], initial_job_idx: int) -> Sequence[JobReturn]:
        setup_globals()
        configure_log(self.config.hydra.hydra_logging, self.config.hydra.verbose)
        Path(str(self.config.hydra.sweep.dir)).mkdir(parents=True, exist_ok=True)
        jobs = [(initial_job_idx + i, list(o)) for i, o in enumerate(job_overrides)]
        returns, failed = self._map("run", jobs)
        if failed is not None or initial_job_idx + len(jobs) >= self._checked:
            self.close()
        configure_log(self.config.hydra.hydra_logging, self.config.hydra.verbose)
        if failed is not None:  # an error outside the task (the task's own are in its JobReturn)
            raise failed[1]
        return [returns[idx] for idx, _ in jobs]

    def _map(self, kind: str, jobs: list[Job]) -> tuple[dict, tuple[int, BaseException] | None]:
        runs = self._open(jobs)
        try:
            return runs.map(kind, jobs)
        except BaseException:
            self._runs = None
            runs.kill()
            raise


def writes_rerun(config: DictConfig, runner: JobRunner, jobs: list[list[str]]) -> bool:
    """Whether a job of the sweep (its ``overrides`` in ``jobs``, on the master ``config``) may write run.rrd:
    ``output.rerun`` of the config or of a job's own overrides (a preset may set it too: only the preload
    depends on this)."""
    if OmegaConf.select(config, "output.rerun", default=False) is True:
        return True
    return any(o.key_or_group == "output.rerun" and o.value() is True
               for overrides in jobs for o in runner.composer.split(overrides)[2])


class _InProcess:
    """The jobs one by one in the launching process."""

    def __init__(self, runner: JobRunner):
        self.runner = runner

    def map(self, kind: str, jobs: list[Job]) -> tuple[dict, tuple[int, BaseException] | None]:
        """``runner.<kind>`` of each job in turn: the results by job number, and the first job that raised
        with its exception (None: none did; the jobs after it are not run)."""
        results = {}
        for idx, overrides in jobs:
            try:
                results[idx] = getattr(self.runner, kind)(idx, overrides)
            except Exception as exc:
                return results, (idx, exc)
        return results, None

    def close(self) -> None:
        pass

    kill = close


class _Workers:
    """``n`` worker processes forked from the fork server, each serving jobs over its own pipe (:func:`_serve`)."""

    def __init__(self, n: int, state: tuple, runner: JobRunner, jobs: list[list[str]], preload: list[str]):
        """Start ``n`` workers with ``state``; while they start (the fork server loads the ``preload`` modules), this
        process composes the configs of the ``jobs``' sets of choices in their order (``runner``'s
        :meth:`~hydra_plugins.flexilc_launcher._job.JobRunner.choice_set`) and pickles each, and hands each worker
        those it made by then; a worker composes the others as it meets them."""
        context = multiprocessing.get_context("forkserver")
        context.set_forkserver_preload(preload)  # the fork server's first start takes it (one per process)
        self.processes, self.pipes = [], []
        self.held: dict = {}  # {job number: the pipe of the worker that kept its build}
        multiprocessing.util.Finalize(self, _kill, args=(self.processes,), exitpriority=0)  # none outlives this process
        starting = threading.Thread(target=self._start, args=(context, n, state))
        starting.start()
        try:
            sets = {}
            for overrides in jobs:
                if not starting.is_alive():
                    break
                choices = runner.composer.split(overrides)[1]
                if choices not in sets:
                    sets[choices] = pickle.dumps(runner.choice_set(choices))
            blob = pickle.dumps(sets)
            starting.join()
            if len(self.processes) < n:
                raise HydraException("hydra/launcher=flexilc: the workers did not start")
        except BaseException:
            starting.join()
            self.kill()
            raise
        for pipe in self.pipes:
            pipe.send(("add", None, blob))

    def _start(self, context, n: int, state: tuple) -> None:
        for _ in range(n):
            mine, theirs = context.Pipe()
            process = context.Process(target=_serve, args=(theirs, *state), name="flexilc-launcher-worker")
            process.start()
            theirs.close()
            self.processes.append(process)
            self.pipes.append(mine)

    def map(self, kind: str, jobs: list[Job]) -> tuple[dict, tuple[int, BaseException] | None]:
        """As :meth:`_InProcess.map`, each job handed to a free worker: the one that checked it first (it
        kept the job's build), then a job no worker holds, then the last of another worker's; after a job
        raised no further one is handed out, and the first of those that raised is returned."""
        own = {pipe: deque() for pipe in self.pipes}
        rest = deque()
        for job in jobs:
            (own[self.held[job[0]]] if job[0] in self.held else rest).append(job)
        busy, results, failed = {}, {}, None

        def hand_out(pipe):
            if failed is None and (own[pipe] or rest or any(own.values())):
                idx, overrides = (own[pipe].popleft() if own[pipe] else rest.popleft() if rest
                                  else max(own.values(), key=len).pop())
                pipe.send((kind, idx, overrides))
                busy[pipe] = idx

        with _ForwardSignals(self):
            for pipe in self.pipes:
                hand_out(pipe)
            while busy:
                for pipe in wait(list(busy)):
                    try:
                        idx, ok, value = _received(pipe)
                    except EOFError:
                        process = self.processes[self.pipes.index(pipe)]
                        process.join()
                        raise HydraException(f"hydra/launcher=flexilc: a worker ended (exit code {process.exitcode}) "
                                             f"while on job {busy[pipe]}") from None
                    del busy[pipe]
                    if not ok:
                        failed = (idx, value) if failed is None or idx < failed[0] else failed
                    elif kind == "check" and value[0]:  # (kept its build, the job's outputs' sizes)
                        self.held[idx] = pipe
                    results[idx] = value
                    hand_out(pipe)
        return results, failed

    def signal(self, signum: int) -> None:
        for process in self.processes:
            if process.is_alive():
                os.kill(process.pid, signum)

    def close(self) -> None:
        for pipe in self.pipes:
            try:
                pipe.send(None)
            except OSError:  # that worker has ended
                pass
        for process in self.processes:
            process.join()

    def kill(self) -> None:
        _kill(self.processes)


def _kill(processes) -> None:
    for process in processes:
        process.kill()
        process.join()


def _serve(pipe, instances, hydra_context, task_function, config) -> None:
    """A worker: Hydra's and flexilc's process state (the config store, job runtime, resolvers) restored as
    the joblib launcher restores them in its workers, then each job that comes over ``pipe`` checked or run
    (:class:`JobRunner`), its result sent back, until ``None`` or the launching process's end.

    A SIGINT or SIGTERM is a stop request for the current job and those to come
    (:class:`flexilc.cli.signals.StopRequest` holds it for the process): they run, and end as interrupted.
    """
    from flexilc.cli.signals import StopRequest
    from flexilc.config.schema import register

    setup_globals()  # Hydra's resolvers, then flexilc's, beside the launching process's singletons
    Singleton.set_state({"instances": instances, "omegaconf_resolvers": BaseContainer._resolvers})
    register()
    runner = JobRunner(hydra_context, task_function, config)

    def request(signum, frame):
        StopRequest.signal = signum

    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, request)
    while True:
        try:
            job = pipe.recv()
        except EOFError:  # the launching process has ended
            return
        if job is None:
            return
        kind, idx, overrides = job
        if kind == "add":  # sets of choices the launching process composed
            runner.add(pickle.loads(overrides))
            continue
        try:
            reply = (idx, True, getattr(runner, kind)(idx, overrides))
        except Exception as exc:
            reply = (idx, False, exc)
        _send(pipe, reply)


def _carried(ok: bool, value) -> BaseException | None:
    """The exception a worker's reply carries: the one the runner raised, or the task's of a failed job."""
    if not ok:
        return value
    return value._return_value if isinstance(value, JobReturn) and value.status == JobStatus.FAILED else None


def _send(pipe, reply: tuple) -> None:
    """Send ``reply`` (job number, whether the runner returned, what it returned or raised) with the
    ``__cause__`` of the exception it carries, which pickling drops (flexilc's error line reads it); an
    exception that cannot be pickled goes as its text (a RuntimeError)."""
    idx, ok, value = reply
    exc = _carried(ok, value)
    cause = None if exc is None else exc.__cause__
    try:
        pipe.send((idx, ok, value, cause))
    except Exception:
        text = RuntimeError(f"{type(exc).__name__}: {exc}" + ("" if cause is None else f": {cause}"))
        if ok:
            value._return_value = text
        else:
            value = text
        pipe.send((idx, ok, value, None))


def _received(pipe) -> tuple:
    """A reply :func:`_send` sent, its exception's ``__cause__`` restored."""
    idx, ok, value, cause = pipe.recv()
    if cause is not None:
        _carried(ok, value).__cause__ = cause
    return idx, ok, value


class _ForwardSignals:
    """While the workers run jobs: the first SIGINT or SIGTERM of the launching process goes on to every worker
    (a terminal's Ctrl-C reaches them already; a ``kill`` of the launching process does not); a second one
    kills the workers and then acts on the launching process as it would have (Python's default: a
    KeyboardInterrupt, or the end of the process)."""

    def __init__(self, workers: _Workers):
        self.workers, self._old = workers, {}

    def _first(self, signum, frame):
        for sig in self._old:
            signal.signal(sig, self._second)
        self.workers.signal(signum)

    def _second(self, signum, frame):
        self.workers.kill()
        for sig, old in self._old.items():
            signal.signal(sig, old)
        signal.raise_signal(signum)

    def __enter__(self):
        for sig in (signal.SIGINT, signal.SIGTERM):
            self._old[sig] = signal.signal(sig, self._first)
        return self

    def __exit__(self, *exc):
        for sig, old in self._old.items():
            signal.signal(sig, old)

"""``flexilc bench``: time one default trial of the compiled kernel, next to plain C and a table reference.

The kernels run the same RK4 trial (T = 3 s, dt = 1 ms, default plant and feedback,
v = 0) alternately in one process, so that machine noise hits them alike; medians and
their ratios are reported. The C twin (``flexilc/sim/kernel_c.c``) is compiled with the
system C compiler at -O2 when one is available. The third is the compiled kernel with the loop's
reference sampled at every step of the grid and read back as ``reference=table`` reads a file
(:func:`flexilc.reference.spline.spline`: the quintic spline's polynomials, one interval per sample),
so ``table_ratio`` is what a sampled reference costs against the closed-form one.

:func:`run_cost` sets a whole run against its kernel, alternately in one process (issue 19): the 30 trials
of :data:`RUN_COST` simulated alone, the same run in memory (``Experiment.run``) and as ``flexilc run``
writes it (``Experiment.run_to``, summary only), and 128 experiments that differ only in ``seed`` built
from one composition (the sweeper's :class:`~hydra_plugins.flexilc_sweeper.flexilc_sweeper.JobConfigs`,
as a sweep's jobs are) with one :class:`~flexilc.config.build.BuildCache`. :func:`startup` times a
whole ``flexilc run trials=1 output.rerun=false`` process against the imports every run needs, and
:func:`tune_cost` a whole ``flexilc tune`` study of :data:`TUNE_STUDY`.
"""

from __future__ import annotations

import ctypes
import dataclasses
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from flexilc.errors import DivergenceError
from flexilc.reference.spline import spline
from flexilc.sim import ClosedLoop

C_SOURCE = Path(__file__).parents[1] / "sim" / "kernel_c.c"
#: The run :func:`run_cost` times: the paper's arm, the pd_q_first law, section 6.3's disturbance (noise, m2 × 1.2).
RUN_COST = ("learner=pd_q_first", "scenario=disturbance")
#: How many experiments (seeds 0, 1, …) :func:`run_cost` builds from one composed config.
SEEDS = 128
#: The command :func:`startup` times, as ``flexilc`` would run it (the issue's start-up figure).
STARTUP_RUN = ("run", "trials=1", "output.rerun=false", "--quiet")
#: The libraries every run imports (the compiled kernels, Hydra's composition, the Parquet writer): the floor of :func:`startup`.
STARTUP_IMPORTS = "import numba, hydra, pyarrow.parquet"
#: The study :func:`tune_cost` times (issue 19: 100 runs in at most 6 s).
TUNE_STUDY = "pd_q_first_disturbance"
#: ``flexilc`` as its console script runs it, for ``python -c`` (the arguments follow).
ENTRY = "import sys; from flexilc.cli.app import main; sys.argv[0] = 'flexilc'; main()"


def _compile_c(workdir: Path):
    cc = shutil.which("cc") or shutil.which("gcc")
    if cc is None:
        return None, "no C compiler found"
    lib = workdir / "kernel_c.so"
    res = subprocess.run([cc, "-O2", "-shared", "-fPIC", "-o", str(lib), str(C_SOURCE), "-lm"],
                         capture_output=True, text=True)
    if res.returncode != 0:
        return None, f"C compile failed: {res.stderr.strip()[:200]}"
    dll = ctypes.CDLL(str(lib))
    ptr = ctypes.POINTER(ctypes.c_double)
    dll.rk4_trial.argtypes = [ptr, ptr, ptr, ptr, ptr, ctypes.c_int, ctypes.c_double, ptr, ptr, ptr]
    dll.rk4_trial.restype = ctypes.c_int
    return dll, None


def trial_ms(loop: ClosedLoop, repeats: int = 20) -> float:
    """Median wall time of one trial (v = 0, exact initial state) of ``loop``, ms, after a warm-up trial."""
    x0, v = loop.initial_state(), np.zeros((loop.grid.n_samples, loop.n_joints))
    if not loop.simulate(x0, v).ok:
        raise DivergenceError(1, 0.0, "the benchmark trial (v = 0) leaves the admissible set; nothing to time")
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        loop.simulate(x0, v)
        times.append(time.perf_counter() - t0)
    return round(1e3 * float(np.median(times)), 4)


def table_loop(loop: ClosedLoop) -> ClosedLoop:
    """``loop`` with its reference replaced by the quintic spline through its samples q_d(t_k) on the grid."""
    return dataclasses.replace(loop, reference=spline(loop.grid.t, loop.reference.sample(loop.grid.t)[0]))


def bench(loop: ClosedLoop, repeats: int = 50) -> dict:
    """Median wall time of one trial, ms, for the compiled kernel, its C twin and the kernel on
    :func:`table_loop` (``table_trial_ms``, ``table_ratio`` to ``trial_ms``)."""
    N, n = loop.grid.n_samples, loop.n_joints
    x0, v = loop.initial_state(), np.zeros((N, n))
    t0 = time.perf_counter()
    first = loop.simulate(x0, v)
    if not first.ok:
        raise DivergenceError(1, float(loop.grid.t[first.bad_sample]),
                              "the benchmark trial (v = 0) leaves the admissible set; nothing to time")
    result = {"trial_ms": None, "first_call_s": round(time.perf_counter() - t0, 3),
              "samples": N, "dt": loop.grid.dt, "T": loop.grid.T, "repeats": repeats}
    with tempfile.TemporaryDirectory() as tmp:
        dll, why = _compile_c(Path(tmp))
        c_call = None
        if dll is not None and n == 2:
            p, fb, ref_p = loop._packed
            X, DDQ, U = np.empty((N, 4 * n)), np.empty((N, n)), np.empty((N, n))
            arrays = [np.ascontiguousarray(a, dtype=np.float64) for a in (p, fb, ref_p, x0, v)]
            ptrs = [a.ctypes.data_as(ctypes.POINTER(ctypes.c_double)) for a in (*arrays, X, DDQ, U)]

            def c_call():
                dll.rk4_trial(*ptrs[:5], N, loop.grid.dt, *ptrs[5:])
            c_call()
            result["c_max_abs_diff"] = float(np.abs(X - first.x).max())
        elif dll is not None:
            why = "the C twin covers the two-link plant only"
        table = table_loop(loop)
        table.simulate(x0, v)  # compiled (or loaded) before the timing
        kernel_times, c_times, table_times = [], [], []
        for _ in range(repeats):
            t0 = time.perf_counter()
            loop.simulate(x0, v)
            kernel_times.append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            table.simulate(x0, v)
            table_times.append(time.perf_counter() - t0)
            if c_call is not None:
                t0 = time.perf_counter()
                c_call()
                c_times.append(time.perf_counter() - t0)
    result["trial_ms"] = round(1e3 * float(np.median(kernel_times)), 4)
    result["table_trial_ms"] = round(1e3 * float(np.median(table_times)), 4)
    result["table_ratio"] = round(result["table_trial_ms"] / result["trial_ms"], 3)
    if c_times:
        result["c_trial_ms"] = round(1e3 * float(np.median(c_times)), 4)
        result["ratio_to_c"] = round(result["trial_ms"] / result["c_trial_ms"], 3)
    else:
        result["c_trial_ms"] = None
        result["c_skipped"] = why
    return result


def machine(load_at_start: float) -> dict:
    """What the figures were measured on: ``cpus`` (os.cpu_count) and ``load_1min`` [at the start, at the end],
    the 1-minute load average (processes running or waiting for a core), so that a figure taken while other work
    held the cores reads as such."""
    return {"cpus": os.cpu_count(), "load_1min": [round(load_at_start, 2), round(os.getloadavg()[0], 2)]}


def _median_ms(times: list[float]) -> float:
    return round(1e3 * float(np.median(times)), 2)


def run_cost(overrides: list[str] | tuple = (), repeats: int = 7) -> dict:
    """What a run of :data:`RUN_COST` (plus ``overrides``) costs against its kernel, medians of ``repeats``
    rounds, each timing in turn (so machine noise hits them alike):

    - ``kernel_30_trials_ms``: the run's trials simulated alone, ``loop.simulate`` on the true loop from the
      run's initial state with the inputs v_k the run learnt, one call after another (ms for all trials);
    - ``run_30_trials_ms``: ``Experiment.run()``, the trials in memory (the driver, noise, learner updates,
      History), and ``run_kernel_ratio`` = run / kernel;
    - ``run_to_30_trials_ms``: ``Experiment.run_to(dir, rerun=False, histories="summary")``, what a
      ``flexilc run`` job does after its build (summary.parquet and run.json), and ``run_to_kernel_ratio``;
    - ``build_128_seeds_s``: :data:`SEEDS` experiments, seeds 0 … 127, built from one composed config
      (``compose_ms``, once), each job's config made by the sweeper's ``JobConfigs`` and built with one
      fresh ``BuildCache`` per round (median of 3 rounds), against ``build_uncached_ms``, one build without it.

    The number of trials is the config's (``trials``, 30 by default: ``trials`` in the result).
    """
    from hydra.core.override_parser.overrides_parser import OverridesParser

    from flexilc.config.build import BuildCache
    from flexilc.config.compose import compose_config
    from flexilc.experiment.experiment import Experiment
    from hydra_plugins.flexilc_sweeper.flexilc_sweeper import JobConfigs

    t0 = time.perf_counter()
    cfg = compose_config([*RUN_COST, *overrides])
    compose_ms = 1e3 * (time.perf_counter() - t0)
    exp = Experiment.from_config(cfg)
    history = exp.run()  # compiled (or loaded) before the timing; its inputs are the ones the kernel is timed on
    if history.status != "complete":
        raise DivergenceError(history.diverged_trial or 1, history.diverged_t or 0.0,
                              f"the benchmark run {' '.join(RUN_COST)} did not complete ({history.status})")
    loop, x0, inputs = exp.loop, exp.loop.initial_state(exp.scenario.delta), list(history.v)
    times: dict[str, list[float]] = {"kernel": [], "run": [], "run_to": []}
    with tempfile.TemporaryDirectory() as out_dir:
        def run_to():
            exp.run_to(out_dir, rerun=False, histories="summary")

        def kernel():
            for v in inputs:
                loop.simulate(x0, v)
        for _ in range(repeats):
            for name, call in (("kernel", kernel), ("run", exp.run), ("run_to", run_to)):
                t0 = time.perf_counter()
                call()
                times[name].append(time.perf_counter() - t0)
    parsed = [OverridesParser.create().parse_overrides([f"seed={seed}"]) for seed in range(SEEDS)]
    jobs = JobConfigs(cfg)
    builds, uncached = [], []
    for _ in range(3):
        cache = BuildCache()
        t0 = time.perf_counter()
        for job in parsed:
            Experiment.from_config(jobs.job(job), cache)
        builds.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        Experiment.from_config(jobs.job([]))
        uncached.append(time.perf_counter() - t0)
    kernel_ms, run_ms, run_to_ms = (_median_ms(times[name]) for name in ("kernel", "run", "run_to"))
    return {"run_cost_config": " ".join([*RUN_COST, *overrides]), "trials": exp.trials, "run_cost_repeats": repeats,
            "kernel_30_trials_ms": kernel_ms, "run_30_trials_ms": run_ms, "run_to_30_trials_ms": run_to_ms,
            "run_kernel_ratio": round(run_ms / kernel_ms, 3), "run_to_kernel_ratio": round(run_to_ms / kernel_ms, 3),
            "compose_ms": round(compose_ms, 1), "build_128_seeds_s": round(float(np.median(builds)), 3),
            "build_uncached_ms": _median_ms(uncached)}


def startup(repeats: int = 3) -> dict:
    """Wall time of a fresh ``flexilc`` process running :data:`STARTUP_RUN` (``startup_run_s``) and of a Python
    process that only imports :data:`STARTUP_IMPORTS` (``startup_imports_s``), s: medians of ``repeats``,
    alternately, after one untimed round (warm file and numba caches). Each run writes into a directory of
    its own, removed afterwards."""
    times: dict[str, list[float]] = {"run": [], "imports": []}
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(repeats + 1):
            for name, args in (("run", ["-c", ENTRY, *STARTUP_RUN, f"hydra.run.dir={tmp}/{i}"]),
                               ("imports", ["-c", STARTUP_IMPORTS])):
                t0 = time.perf_counter()
                subprocess.run([sys.executable, *args], check=True, capture_output=True)
                if i:
                    times[name].append(time.perf_counter() - t0)
    return {"startup_run_s": round(float(np.median(times["run"])), 3),
            "startup_imports_s": round(float(np.median(times["imports"])), 3)}


def tune_cost(budget: int, study: str = TUNE_STUDY) -> dict:
    """Wall time of a fresh ``flexilc tune STUDY --budget BUDGET`` process, s (``tune_s``), with the best value it
    found and the shipped parameters' value, rad (``tune_best_rad``, ``tune_shipped_rad``, from its closing line).
    The study is new each time (its journal and preset in a temporary directory), so every bench times the same
    ``budget`` runs from the study's sampler seed. Without Optuna (the tune extra) ``tune_s`` is None and
    ``tune_skipped`` says why."""
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        done = subprocess.run([sys.executable, "-c", ENTRY, "tune", study, "--budget", str(budget), "--out", tmp,
                               "--progress", "never"], cwd=tmp, capture_output=True, text=True)
        wall = time.perf_counter() - t0
    found = re.search(r"best (\S+) rad against (\S+) rad shipped", done.stdout)
    if done.returncode or found is None:
        return {"tune_s": None, "tune_skipped": (done.stderr.strip() or done.stdout.strip()).splitlines()[-1]}
    return {"tune_study": study, "tune_budget": budget, "tune_s": round(wall, 3),
            "tune_best_rad": float(found[1]), "tune_shipped_rad": float(found[2])}

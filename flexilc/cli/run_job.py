"""The job behind ``flexilc run``: build the experiment from config, run it, write its outputs."""

from __future__ import annotations

import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from hydra.core.hydra_config import HydraConfig
from hydra.types import RunMode
from omegaconf import DictConfig, OmegaConf

from flexilc.cli.progress import check_mode, progress
from flexilc.cli.signals import StopRequest
from flexilc.errors import ConfigError, DivergenceError, Interrupted
from flexilc.experiment.record import RUN_FILE, RunRecord
from flexilc.run.outcome import DIVERGED, INTERRUPTED, Outcome

_SWEEPS: dict = {}  # {sweep directory: SweepJobs}, the sweep this process runs jobs of now


@dataclass
class SweepJobs:
    """What the jobs of one sweep that a process runs share: ``cache``, the
    :class:`~flexilc.config.build.BuildCache` (the plant, loops and checks built once per distinct plant,
    feedback, reference, scenario and sim config), ``built``, the experiments built by the launcher's
    check of jobs (:func:`build_job`) that have not run yet, by job number, and ``checks``, what that check
    computes once (:func:`check_outputs`)."""

    cache: object
    built: dict = field(default_factory=dict)
    checks: dict = field(default_factory=dict)


def sweep_jobs(sweep_dir: str) -> SweepJobs:
    """The :class:`SweepJobs` of the sweep in ``sweep_dir``, for the jobs a process runs of it (the basic
    launcher's, or a flexilc launcher worker's); a new sweep starts afresh, so a file a plant or reference
    reads is read again."""
    from flexilc.config.build import BuildCache

    if sweep_dir not in _SWEEPS:
        _SWEEPS.clear()
        _SWEEPS[sweep_dir] = SweepJobs(BuildCache())
    return _SWEEPS[sweep_dir]


def execute(cfg: DictConfig, out_dir: Path, job: dict | None = None, cache=None, built=None,
            checks: dict | None = None) -> tuple[Outcome, dict]:
    """Run the experiment of ``cfg``, streaming its outputs into ``out_dir``.

    ``job`` (Hydra's job number and overrides) is kept in run.json; ``cache`` is the sweep's
    :class:`~flexilc.config.build.BuildCache`; ``built``, the experiment :func:`build_job` built and checked
    from ``cfg`` (None: build it here), and ``checks`` what that check kept (:func:`checked_sinks`: the
    sinks it resolved). Returns how it ended and the final run.json content. Raises
    ConfigError for bad values; run.json is written in every case: ``running`` first, then the final
    status once (:class:`~flexilc.experiment.record.RunRecord`).
    """
    from flexilc.config.build import run_keys  # the numeric core, imported where a job runs
    from flexilc.experiment.experiment import Experiment
    from flexilc.experiment.sinks import check_sinks

    out_dir.mkdir(parents=True, exist_ok=True)
    if (out_dir / RUN_FILE).exists():
        raise ConfigError(f"{out_dir} holds another run's results ({RUN_FILE}); choose another hydra.run.dir")
    stop = StopRequest()
    record = RunRecord(out_dir, signal=lambda: stop.name or None, **run_keys(cfg), output_dir=str(out_dir), job=job)
    record.start()
    exp = built
    if exp is None:
        try:
            exp = Experiment.from_config(cfg, cache=cache)
            entries = check_sinks(cfg.output)
        except ConfigError as exc:
            record.fail(str(exc))
            raise
    else:
        entries = checked_sinks(cfg, {} if checks is None else checks)
    for message in exp.warnings:
        print(f"flexilc: warning: {message}", file=sys.stderr)
    with stop:  # a signal ends the run after the current trial; the writes complete
        try:
            with progress(exp.trials, f"{exp.keys['learner']}/{exp.keys['scenario']}", cfg.output.progress) as bar:
                outcome = exp.run_to(out_dir, rerun=cfg.output.rerun, histories=cfg.output.histories,
                                     on_trial=lambda k: bar.update(), should_stop=stop, record=record,
                                     sink_entries=entries)
        except Exception as exc:  # the outputs were dropped; say so instead of leaving `running`
            record.fail(f"{type(exc).__name__}: {exc}")
            raise
    info = record.final
    notes = outcome.learner_notes
    if notes:  # one line; run.json's learner_notes has them all
        more = f" (and {len(notes) - 1} more, see run.json learner_notes)" if len(notes) > 1 else ""
        print(f"flexilc: warning: learner: {notes[0]}{more}", file=sys.stderr)
    if outcome.status == INTERRUPTED:
        raise Interrupted(f"{stop.name}: stopped after {info['trials_completed']} of {exp.trials} trials, "
                          f"which are written to {out_dir}")
    return outcome, info


def check_job(cfg: DictConfig, cache: dict) -> dict[str, float]:
    """Every check of a job's values that :func:`execute` would make, without running it (the sweeper's
    check of each job before the first starts): the build's (:func:`flexilc.config.build.check_run`)
    and the outputs' (:func:`check_outputs`), with what they compute once per sweep kept in ``cache``.
    Returns the job's outputs' sizes ({file name: bytes}, :func:`flexilc.experiment.sinks.disk_need`)."""
    from flexilc.config.build import check_run

    samples, joints = check_run(cfg, cache)
    return check_outputs(cfg, cache, samples, joints)


def check_outputs(cfg: DictConfig, cache: dict, samples: int, joints: int) -> dict[str, float]:
    """The checks of ``output.histories``, ``output.sinks`` and ``output.progress`` a run makes, once per
    distinct ``output`` node (its resolved values: each sink's class is imported and its parameters
    bound) in ``cache``; returns the sizes of the files ({file name: bytes}) of ``cfg.trials`` trials of
    ``samples`` samples × ``joints`` joints (:func:`flexilc.experiment.sinks.disk_need`), kept in ``cache`` too."""
    from flexilc.experiment.sinks import disk_need

    key = _output_key(cfg)
    entries = checked_sinks(cfg, cache, key)
    sized = (key, cfg.trials, samples, joints)
    if sized not in cache:
        cache[sized] = disk_need(entries, cfg.trials, samples, joints)
    return cache[sized]


def _output_key(cfg: DictConfig) -> tuple[str, str]:
    """The key of ``cfg``'s ``output`` node (its resolved values) in a checks cache."""
    return "output", repr(OmegaConf.to_container(cfg.output, resolve=True))


def checked_sinks(cfg: DictConfig, cache: dict, key: tuple[str, str] | None = None) -> dict:
    """The checks of ``output.histories``, ``output.sinks`` and ``output.progress``, once per distinct ``output``
    node (``key``, :func:`_output_key`) in ``cache``: the sinks' entries (:func:`flexilc.experiment.sinks.check_sinks`),
    resolved once for the sizes of :func:`check_outputs` and for the job's run (about 3 ms each time)."""
    from flexilc.experiment.sinks import check_sinks
    from flexilc.io.parquet import check_histories

    key = _output_key(cfg) if key is None else key
    if key not in cache:
        check_histories(cfg.output.histories)
        entries = check_sinks(cfg.output)
        check_mode(cfg.output.progress)
        cache[key] = entries
    return cache[key]


def build_job(cfg: DictConfig, sweep_dir: str, num: int) -> dict[str, float]:
    """Build job ``num`` of the sweep in ``sweep_dir`` from its config ``cfg``, with every check
    :func:`execute` makes before the first trial (the build's, :func:`check_outputs`), and keep the
    experiment for the job's run in this process (``hydra/launcher=flexilc`` checks a sweep's jobs so,
    where they run: a build is the check, and the run builds nothing again). Returns the job's outputs'
    sizes as :func:`check_job`; raises ConfigError as :func:`execute` would, keeping nothing."""
    from flexilc.experiment.experiment import Experiment

    jobs = sweep_jobs(sweep_dir)
    exp = Experiment.from_config(cfg, cache=jobs.cache)
    sizes = check_outputs(cfg, jobs.checks, exp.loop.grid.n_samples, exp.loop.plant.n_joints)
    jobs.built[num] = exp
    return sizes


def refuse_used_run_dir(args: list[str]) -> None:
    """Refuse ``hydra.run.dir=DIR`` when DIR holds another run, before Hydra writes its snapshot there."""
    if {"-m", "--multirun"} & set(args):
        return
    for arg in args:
        key, _, value = arg.partition("=")
        if key.lstrip("+~") == "hydra.run.dir" and (Path(value) / RUN_FILE).exists():
            raise ConfigError(f"hydra.run.dir={value} holds another run's results ({RUN_FILE}); choose another directory")


#: Learners that converge on the paper's arm with the shipped settings (README tables), suggested when
#: the error grew; the first that is not the run's own.
CONVERGENT = ("pd_q_first", "norm_optimal")
#: The README section that explains why the paper's laws make the error grow on this arm.
WHY_SECTION = "Will it converge? `flexilc analyze`"


def closing_lines(info: dict, first: np.ndarray, out_dir: Path, rerun: bool) -> list[str]:
    """What ``flexilc run`` prints when a run is complete (at most four lines): where it went; max|e_q|
    per joint from trial 1 to the last (rad) with their ratio, and whether it fell or grew; for a grown
    error, why and a learner that converges; the commands that look at the run.

    ``first`` is trial 1's max|e_q| per joint (rad, shape (n,)); ``rerun``: whether run.rrd was written.
    """
    K, last = info["trials_completed"], np.asarray(info["max_abs_e_q_last"])
    lines = [f"flexilc: {info['learner']}/{info['scenario']}: {K} trial{'s' * (K > 1)} complete -> {out_dir}"]
    if K == 1:
        lines.append(f"  max|e_q| at trial 1: {', '.join(f'joint {j} {m:.4g} rad' for j, m in enumerate(last, 1))}")
    else:
        ratio = last / first
        per_joint = ", ".join(f"joint {j} {a:.4g} -> {b:.4g} rad (×{r:.3g})"
                              for j, (a, b, r) in enumerate(zip(first, last, ratio, strict=True), 1))
        grew = [j for j, r in enumerate(ratio, 1) if r > 1]
        if not grew:
            verdict = "the error fell"
        elif len(grew) == len(ratio):
            verdict = "the error grew"
        else:
            verdict = f"the error grew on joint {', '.join(map(str, grew))} and fell on the others"
        lines.append(f"  max|e_q| from trial 1 to {K}: {per_joint}: {verdict}")
        if grew:
            other = next(name for name in CONVERGENT if name != info["learner"])
            lines.append(f"  the paper's laws make the error grow on this arm: README, section \"{WHY_SECTION}\"; "
                         f"learner={other} converges")
    looks = [f"flexilc figures {out_dir}", *([f"flexilc view {out_dir}"] if rerun else [])]
    lines.append(f"  look at it: {', '.join(looks)}")
    return lines


@dataclass(frozen=True)
class RunTask:
    """Hydra task function of ``flexilc run``: ``quiet`` keeps the closing account of a single run to one
    line (a sweep's jobs print one line each anyway). A picklable object, so launchers can ship it."""

    quiet: bool = False

    def __call__(self, cfg: DictConfig) -> dict:
        from flexilc.io.parquet import first_trial_max_abs_e_q

        hydra = HydraConfig.get()
        out_dir = Path(hydra.runtime.output_dir)
        num = hydra.job.get("num")
        sweep = sweep_jobs(str(hydra.sweep.dir)) if hydra.mode == RunMode.MULTIRUN else SweepJobs(None)
        outcome, info = execute(cfg, out_dir, job={"num": num, "overrides": list(hydra.overrides.task)},
                                cache=sweep.cache, built=sweep.built.pop(num, None), checks=sweep.checks)
        K = info["trials_completed"]
        if outcome.status == DIVERGED:
            raise DivergenceError(outcome.diverged_trial, outcome.diverged_t,
                                  f"{outcome.diverged_reason}; {K} finished trials kept in {out_dir}")
        if self.quiet or hydra.mode == RunMode.MULTIRUN:
            m = np.array(info["max_abs_e_q_last"])
            print(f"flexilc: {info['learner']}/{info['scenario']}: {K} trials complete, "
                  f"max|e_q| at trial {K} = {np.array2string(m, precision=4)} rad -> {out_dir}")
            return info
        first = first_trial_max_abs_e_q(out_dir)
        print("\n".join(closing_lines(info, first, out_dir, rerun=bool(cfg.output.rerun))))
        return info


#: The task function with the default closing account (``flexilc reproduce`` runs it as a sweep).
run_task = RunTask()

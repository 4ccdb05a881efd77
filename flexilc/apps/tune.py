"""``flexilc tune``: a learner's parameters tuned on a scenario with Optuna, written as a preset.

The study starts from the shipped values (an enqueued first run), so its best is never worse.

Why Optuna itself and not Hydra's Optuna sweeper: hydra-optuna-sweeper 1.3.0 pins Optuna 2.10
(2021) and needs the task to return a float, where ``flexilc run`` returns its run record. Here
each Optuna trial is one run of :class:`flexilc.Experiment` per seed in this process (the same object
``flexilc run`` builds, so the numbers are the run's), scored by :class:`Scorer`.

What a run costs: the study's config is composed once and each parameter set's config made from it by
applying the set's values (the sweeper's :class:`~hydra_plugins.flexilc_sweeper.flexilc_sweeper.JobConfigs`),
built with one :class:`~flexilc.config.build.BuildCache`; the runs whose parameters do not wait on one
another's results (the enqueued shipped values and TPE's random start-up trials, and a set's seeds) run as
one :class:`~flexilc.Batch`. Each trial's parameters and value are those of evaluating the trials one by
one for the same sampler seed (``tests/apps/test_tune.py``).

The study lives in Optuna's journal file (``outputs/tune/<name>.log``, Optuna's
``JournalStorage``), whose appends are held in memory and written at once about every
:data:`FLUSH_S` seconds and when the command ends or is interrupted (:class:`HeldJournal`): an SQLite
study writes every trial in its own transactions, 110-180 ms a trial on this machine against 5-8 ms, more
than the runs. One session at a time per study file. Another storage (``storage=`` an Optuna URL,
``sqlite:///…``) is used as Optuna uses it. Running the command again resumes the study and runs what is
left of the budget. The best parameters become an experiment preset, ``experiments/<preset>.yaml``, that
``flexilc run experiment=<preset>`` takes.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
from omegaconf import OmegaConf
from omegaconf.errors import OmegaConfBaseException

from flexilc.config.compose import CONFIG_DIR
from flexilc.config.schema import TuneConfig
from flexilc.errors import ConfigError

TUNE_DIR = Path(CONFIG_DIR) / "tune"
PRESET_DIR = Path(CONFIG_DIR) / "experiment"
#: TPE's random start-up trials (Optuna's default): their parameters wait on no result.
STARTUP_TRIALS = 10
#: Seconds between two writes of the journal file (:class:`HeldJournal`).
FLUSH_S = 2.0


def load_spec(name: str) -> TuneConfig:
    """The study ``conf/tune/<name>.yaml``, checked against :class:`TuneConfig`."""
    path = TUNE_DIR / f"{name}.yaml"
    if not path.exists():
        known = ", ".join(sorted(p.stem for p in TUNE_DIR.glob("*.yaml")))
        raise ConfigError(f"no tuning study {name!r} in {TUNE_DIR} (known: {known})")
    try:
        spec = OmegaConf.merge(OmegaConf.structured(TuneConfig), OmegaConf.load(path))
    except OmegaConfBaseException as exc:
        raise ConfigError(f"{path}: {' '.join(str(exc).split())}") from None
    spec = OmegaConf.to_object(spec)
    if not spec.params:
        raise ConfigError(f"{path}: params is empty: name at least one override key to tune")
    for key, r in spec.params.items():
        if not r.low < r.high or (r.log and r.low <= 0):
            raise ConfigError(f"{path}: params.{key} needs low < high (and low > 0 on a log scale), got {r.low}, {r.high}")
    if spec.budget < 1 or spec.trial < 1:
        raise ConfigError(f"{path}: budget and trial must be ≥ 1, got {spec.budget}, {spec.trial}")
    return spec


def shipped(spec: TuneConfig, cfg) -> dict:
    """The tuned keys' values in the shipped configuration ``cfg`` (composed from ``spec.run`` alone), clipped
    to their ranges."""
    out = {}
    for key, r in spec.params.items():
        value = float(np.clip(OmegaConf.select(cfg, key), r.low, r.high))
        out[key] = int(round(value)) if r.integer else value
    return out


def suggest(trial, spec: TuneConfig) -> list[str]:
    """The overrides of one Optuna trial: a value for each tuned key, from its range."""
    out = []
    for key, r in spec.params.items():
        if r.integer:
            value = trial.suggest_int(key, int(r.low), int(r.high), step=r.step, log=r.log)
        else:
            value = trial.suggest_float(key, r.low, r.high, log=r.log)
        out.append(f"{key}={value}")
    return out


class Scorer:
    """The objective of a study: the worst joint's max|e_q| at trial ``spec.trial`` (rad), the largest over
    ``spec.seeds``, or ``spec.diverged`` if a run diverges before it; each parameter set's runs built from one
    composition of ``spec.run`` and run with the other sets' as one :class:`~flexilc.Batch` of ``workers``."""

    def __init__(self, spec: TuneConfig, workers: int | None = None):
        from hydra.core.override_parser.overrides_parser import OverridesParser

        from flexilc.config.build import BuildCache
        from flexilc.config.compose import compose_config
        from hydra_plugins.flexilc_sweeper.flexilc_sweeper import JobConfigs

        self.spec, self.workers = spec, workers
        self._jobs = JobConfigs(compose_config(list(spec.run)))
        self._cache, self._parser = BuildCache(), OverridesParser.create()

    def config(self, overrides: list[str]):
        """The config of ``spec.run`` with the plain value ``overrides`` applied, as composing them would make
        it; the scorer's working copy, which the next call changes."""
        return self._jobs.job(self._parser.parse_overrides(list(overrides)))

    def experiments(self, overrides: list[str]) -> list:
        """The runs of the parameter set ``overrides``, one per seed; ConfigError if the build refuses them."""
        from flexilc.experiment.experiment import Experiment

        out = []
        for seed in self.spec.seeds:
            cfg = self.config([*overrides, f"trials={self.spec.trial}", f"seed={seed}"])
            out.append(replace(Experiment.from_config(cfg, self._cache), config=None))  # the run needs no config
        return out

    def scores(self, sets: list[list[str]]) -> list:
        """Score of each parameter set in ``sets``, all run as one batch: (score, how it ended), or the
        :class:`~flexilc.errors.ConfigError` that refused the set."""
        from flexilc.experiment.batch import Batch

        runs, out = [], []
        for overrides in sets:
            try:
                runs.append(self.experiments(overrides))
            except ConfigError as exc:
                runs.append(exc)
        histories = iter(Batch([e for r in runs if isinstance(r, list) for e in r], self.workers).run())
        for r in runs:
            out.append(r if isinstance(r, ConfigError) else self._score([next(histories) for _ in r]))
        return out

    def score(self, overrides: list[str]) -> tuple[float, str]:
        """(score, how it ended) of one parameter set; ConfigError if the build refuses it."""
        [result] = self.scores([overrides])
        if isinstance(result, ConfigError):
            raise result
        return result

    def _score(self, histories) -> tuple[float, str]:
        worst = 0.0
        for seed, history in zip(self.spec.seeds, histories, strict=True):
            if history.status == "diverged" or history.n_trials < self.spec.trial:
                return self.spec.diverged, f"diverged in trial {history.diverged_trial} (seed {seed})"
            worst = max(worst, float(history.max_abs("e_q")[-1].max()))
        return worst, "complete"


class HeldJournal:
    """An Optuna journal backend on the file ``path`` (``JournalFileBackend``) whose appends are held in memory
    until :meth:`flush` writes them in one append (one fsync); the study reads what is held as if it were
    written (Optuna's ``JournalStorage(HeldJournal(path))``). It assumes no other process appends to the file
    meanwhile."""

    def __init__(self, path: Path):
        from optuna.storages.journal import JournalFileBackend

        self._file = JournalFileBackend(str(path))
        self._written = sum(1 for _ in self._file.read_logs(0))
        self._held: list[dict] = []
        self._flushed = time.monotonic()

    def read_logs(self, log_number_from: int):
        if log_number_from < self._written:
            yield from self._file.read_logs(log_number_from)
        yield from self._held[max(0, log_number_from - self._written):]

    def append_logs(self, logs: list[dict]) -> None:
        self._held.extend(logs)

    def flush(self, every: float = 0.0) -> None:
        """Write what is held, if ``every`` seconds passed since the last write (0: now)."""
        if self._held and time.monotonic() - self._flushed >= every:
            self._file.append_logs(self._held)
            self._written += len(self._held)
            self._held = []
            self._flushed = time.monotonic()


@dataclass
class TuneResult:
    """How a study stands after :func:`tune`."""
    best_value: float
    best_overrides: list[str]
    runs: int          # finished runs in the study (all sessions)
    new_runs: int      # runs of this call
    diverged: int      # finished runs that diverged
    baseline: float    # the shipped configuration's objective (the run overrides alone)
    preset: Path
    storage: str


def _study(name: str, storage, sampler):
    """The study ``name`` in ``storage`` (created, or loaded to resume); a storage URL Optuna cannot open (no
    such dialect, not a URL, its driver not installed) is a :class:`ConfigError` naming it."""
    import optuna
    from sqlalchemy.exc import SQLAlchemyError  # Optuna's RDB storage is SQLAlchemy's

    try:
        return optuna.create_study(study_name=name, storage=storage, direction="minimize", load_if_exists=True,
                                   sampler=sampler)
    except (SQLAlchemyError, ImportError, ValueError) as exc:
        raise ConfigError(f"--storage {storage!r} is not a storage Optuna can open ({' '.join(str(exc).split())}); "
                          "give an SQLAlchemy URL such as sqlite:///study.db, or leave --storage out for the "
                          "journal file") from None


def tune(name: str, budget: int | None = None, storage: str | None = None, preset_dir: Path | None = None,
         on_run: Callable[[int, float, float], None] | None = None, workers: int | None = None) -> TuneResult:
    """Run (or resume) the study ``conf/tune/<name>.yaml`` up to its budget; write the best preset.

    ``storage``: an Optuna storage URL, or None for the journal file ``outputs/tune/<name>.log``.
    ``on_run(number, value, best)`` after each finished run; ``workers``: the batch's threads
    (:class:`~flexilc.Batch`, None: one per core)."""
    try:
        import optuna
    except ImportError:
        raise ConfigError('flexilc tune needs Optuna, the tune extra: pip install -e ".[tune]"') from None
    from optuna.storages import JournalStorage
    from optuna.trial import TrialState

    spec = load_spec(name)
    budget = spec.budget if budget is None else budget
    journal = None
    if storage is None:
        Path("outputs/tune").mkdir(parents=True, exist_ok=True)
        storage = f"outputs/tune/{name}.log"
        journal = HeldJournal(Path(storage))
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    sampler = optuna.samplers.TPESampler(seed=spec.sampler_seed, n_startup_trials=STARTUP_TRIALS)
    study = _study(name, storage if journal is None else JournalStorage(journal), sampler)
    scorer, pending = Scorer(spec, workers), []
    if not study.trials:  # the shipped values first, so the best is never worse than what ships
        study.enqueue_trial(shipped(spec, scorer.config([])))
    left = new_runs = max(0, budget - len(study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,))))
    try:
        while left:
            # the trials whose parameters wait on no result: TPE's start-up ones (and the enqueued), else one
            started = len(study.get_trials(deepcopy=False, states=(TrialState.COMPLETE, TrialState.PRUNED)))
            for _ in range(min(left, max(1, STARTUP_TRIALS - started))):
                trial = study.ask()
                pending.append((trial, suggest(trial, spec)))
            for result in scorer.scores([o for _, o in pending]):
                trial, overrides = pending[0]
                trial.set_user_attr("overrides", overrides)
                if isinstance(result, ConfigError):  # as study.optimize(catch=(ConfigError,)) reports it
                    optuna.logging.get_logger("optuna").warning(
                        f"Trial {trial.number} failed with parameters: {trial.params} because of the following error: "
                        f"{result!r}.")
                    study.tell(trial, state=TrialState.FAIL)
                else:
                    trial.set_user_attr("ended", result[1])
                    study.tell(trial, result[0])
                pending.pop(0)
                left -= 1
                if on_run is not None and not isinstance(result, ConfigError):
                    on_run(trial.number + 1, result[0], study.best_value)
            if journal is not None:
                journal.flush(every=FLUSH_S)
    finally:  # an interrupted batch's trials end failed, as study.optimize leaves them; what finished is kept
        for trial, _ in pending:
            study.tell(trial, state=TrialState.FAIL)
        if journal is not None:
            journal.flush()
    done = [t for t in study.trials if t.state == TrialState.COMPLETE]
    if not done:
        raise ConfigError(f"no run of study {name!r} finished: every parameter set was refused (see conf/tune/{name}.yaml)")
    best = study.best_trial
    baseline, _ = scorer.score([])
    overrides = best.user_attrs["overrides"]
    path = write_preset(spec, scorer.config(overrides), overrides, best.value, baseline, len(done), storage,
                        Path(preset_dir) if preset_dir else PRESET_DIR)
    return TuneResult(best_value=best.value, best_overrides=best.user_attrs["overrides"], runs=len(done),
                      new_runs=new_runs,
                      diverged=sum(t.user_attrs.get("ended", "").startswith("diverged") for t in done),
                      baseline=baseline, preset=path, storage=storage)


def write_preset(spec: TuneConfig, cfg, overrides: list[str], value: float, baseline: float, runs: int, storage: str,
                 out_dir: Path) -> Path:
    """``<out_dir>/<spec.preset>.yaml``: the run's config groups as defaults, every other run override and
    tuned value in full (a tuned list entry writes its whole list), the learner renamed ``<name>_tuned``;
    ``cfg`` is the config of ``spec.run`` and ``overrides``."""
    run = {key.lstrip("+"): value for key, value in (o.split("=", 1) for o in spec.run)}
    groups = {key: value for key, value in run.items() if (Path(CONFIG_DIR) / key).is_dir()}
    values = OmegaConf.create()
    for key in [*(k for k in run if k not in groups), *spec.params]:
        parts = key.split(".")
        while parts[-1].isdigit():  # learner.B.0 -> the whole learner.B
            parts.pop()
        path = ".".join(parts)
        OmegaConf.update(values, path, OmegaConf.select(cfg, path), force_add=True)
    OmegaConf.update(values, "learner.name", f"{cfg.learner.name}_tuned", force_add=True)
    header = [
        "# @package _global_",
        f"# Written by `flexilc tune` ({runs} runs, Optuna TPE, sampler seed {spec.sampler_seed}; study {storage}).",
        f"# Objective: worst-joint max|e_q| at trial {spec.trial}, seeds {list(spec.seeds)}: {value:.4g} rad tuned,",
        f"# {baseline:.4g} rad with the shipped `{' '.join(spec.run)}`.",
        "defaults:",
        *[f"  - override /{group}: {option}" for group, option in groups.items()],
    ]
    out_dir.mkdir(parents=True, exist_ok=True)
    path = out_dir / f"{spec.preset}.yaml"
    path.write_text("\n".join(header) + "\n" + OmegaConf.to_yaml(values))
    return path


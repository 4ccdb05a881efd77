"""``flexilc tune``: a learner's parameters tuned on a scenario with Optuna, written as a preset.

The study starts from the shipped values (an enqueued first run), so its best is never worse.

Why Optuna itself and not Hydra's Optuna sweeper: hydra-optuna-sweeper 1.3.0 pins Optuna 2.10
(2021) and needs the task to return a float, where ``flexilc run`` returns its run record. Here
each Optuna trial is one run of :class:`flexilc.Experiment` in this process (the same object
``flexilc run`` builds, so the numbers are the run's), scored by :func:`objective`.

The study lives in an SQLite file (``outputs/tune/<name>.db``): running the command again
resumes it and runs what is left of the budget. The best parameters become an experiment
preset, ``experiments/<preset>.yaml``, that ``flexilc run experiment=<preset>`` takes.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from omegaconf import OmegaConf
from omegaconf.errors import OmegaConfBaseException

from flexilc.config.compose import CONFIG_DIR
from flexilc.config.schema import TuneConfig
from flexilc.errors import ConfigError

TUNE_DIR = Path(CONFIG_DIR) / "tune"
PRESET_DIR = Path(CONFIG_DIR) / "experiment"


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


def shipped(spec: TuneConfig) -> dict:
    """The tuned keys' values in the shipped configuration (``spec.run`` alone), clipped to their ranges."""
    from flexilc.config.compose import compose_config

    cfg = compose_config(list(spec.run))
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


def objective(overrides: list[str], spec: TuneConfig) -> tuple[float, str]:
    """Score of one parameter set: the worst joint's max|e_q| at trial ``spec.trial`` (rad), the largest
    over ``spec.seeds``; ``spec.diverged`` if a run diverges before it. Returns (score, how it ended)."""
    from flexilc.experiment.experiment import Experiment

    worst = 0.0
    for seed in spec.seeds:
        exp = Experiment.from_overrides(*spec.run, *overrides, f"trials={spec.trial}", f"seed={seed}")
        history = exp.run()
        if history.status == "diverged" or history.n_trials < spec.trial:
            return spec.diverged, f"diverged in trial {history.diverged_trial} (seed {seed})"
        worst = max(worst, float(history.max_abs("e_q")[-1].max()))
    return worst, "complete"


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


def tune(name: str, budget: int | None = None, storage: str | None = None, preset_dir: Path | None = None,
         on_run: Callable[[int, float, float], None] | None = None) -> TuneResult:
    """Run (or resume) the study ``conf/tune/<name>.yaml`` up to its budget; write the best preset."""
    try:
        import optuna
    except ImportError:
        raise ConfigError('flexilc tune needs Optuna, the tune extra: pip install -e ".[tune]"') from None

    spec = load_spec(name)
    budget = spec.budget if budget is None else budget
    if storage is None:
        Path("outputs/tune").mkdir(parents=True, exist_ok=True)
        storage = f"sqlite:///outputs/tune/{name}.db"
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    study = optuna.create_study(study_name=name, storage=storage, direction="minimize", load_if_exists=True,
                                sampler=optuna.samplers.TPESampler(seed=spec.sampler_seed))
    if not study.trials:  # the shipped values first, so the best is never worse than what ships
        study.enqueue_trial(shipped(spec))
    done = [t for t in study.trials if t.state == optuna.trial.TrialState.COMPLETE]
    left = max(0, budget - len(done))

    def run(trial) -> float:
        overrides = suggest(trial, spec)
        value, ended = objective(overrides, spec)
        trial.set_user_attr("ended", ended)
        trial.set_user_attr("overrides", overrides)
        return value

    def report(study, trial) -> None:
        if on_run is not None and trial.value is not None:
            on_run(trial.number + 1, trial.value, study.best_value)

    if left:
        study.optimize(run, n_trials=left, callbacks=[report], catch=(ConfigError,))
    done = [t for t in study.trials if t.state == optuna.trial.TrialState.COMPLETE]
    if not done:
        raise ConfigError(f"no run of study {name!r} finished: every parameter set was refused (see conf/tune/{name}.yaml)")
    best = study.best_trial
    baseline, _ = objective([], spec)
    path = write_preset(spec, best.user_attrs["overrides"], best.value, baseline, len(done), storage,
                        Path(preset_dir) if preset_dir else PRESET_DIR)
    return TuneResult(best_value=best.value, best_overrides=best.user_attrs["overrides"], runs=len(done),
                      new_runs=left, diverged=sum(t.user_attrs.get("ended", "").startswith("diverged") for t in done),
                      baseline=baseline, preset=path, storage=storage)


def write_preset(spec: TuneConfig, overrides: list[str], value: float, baseline: float, runs: int, storage: str,
                 out_dir: Path) -> Path:
    """``<out_dir>/<spec.preset>.yaml``: the run's config groups as defaults, every other run override and
    tuned value in full (a tuned list entry writes its whole list), the learner renamed ``<name>_tuned``."""
    from flexilc.config.compose import compose_config

    cfg = compose_config([*spec.run, *overrides])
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


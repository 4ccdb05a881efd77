"""``flexilc reproduce`` and ``flexilc figures``: the paper's section 6 from presets to report."""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path

from omegaconf import OmegaConf
from omegaconf.errors import OmegaConfBaseException

from flexilc.apps.report import judge, write_report
from flexilc.cli.hydra_entry import run_hydra
from flexilc.cli.run_job import run_task
from flexilc.config.compose import CONFIG_DIR
from flexilc.config.schema import ReproduceConfig
from flexilc.errors import ConfigError
from flexilc.experiment.saved import find_runs
from flexilc.plots.trials import Drawing, render_all

PRESET_PREFIX = "sec6_"


def load_reproduce_config() -> ReproduceConfig:
    try:
        merged = OmegaConf.merge(OmegaConf.structured(ReproduceConfig),
                                 OmegaConf.load(Path(CONFIG_DIR) / "reproduce.yaml"))
    except (OSError, OmegaConfBaseException) as exc:  # missing file, typo or wrong type
        raise ConfigError(f"conf/reproduce.yaml: {' '.join(str(exc).split())}") from exc
    return OmegaConf.to_object(merged)


def section6_presets(spec: ReproduceConfig) -> list[str]:
    """Names of the experiment presets of section 6 that cover the configured families and scenarios."""
    learners = {m for members in spec.groups.values() for m in members}
    names = sorted(p.stem for p in (Path(CONFIG_DIR) / "experiment").glob(f"{PRESET_PREFIX}*.yaml"))
    chosen = [n for n in names if any(n.endswith(f"_{s}_{m}") for s in spec.scenarios for m in learners)]
    if not chosen:
        raise ConfigError(f"no {PRESET_PREFIX}* preset in experiments/ matches conf/reproduce.yaml")
    return chosen


def skip_line(path: Path, why: str) -> None:
    """One stderr line per run directory a reader skips."""
    print(f"flexilc: skipped {path}: {why}", file=sys.stderr)


def figures(run_dir: Path, out_dir: Path | None = None) -> tuple[Path, list[str]]:
    """Render the comparison figures of every saved run under ``run_dir`` (no simulation)."""
    spec = load_reproduce_config()
    runs = find_runs(run_dir, report=skip_line)
    out = Path(out_dir) if out_dir else Path(run_dir) / "figures"
    return out, render_all(runs, spec.groups, list(spec.shown_trials), out, workers=os.cpu_count() or 1)


#: Overrides that would change what reproduce compares, and the fewest trials its verdicts need.
COMPARED_KEYS = ("learner", "scenario", "experiment")
MIN_TRIALS = 10


def check_reproduce_overrides(extra: list[str], spec: ReproduceConfig) -> None:
    """Refuse overrides that change the comparison, and too few trials for a verdict."""
    for arg in extra:
        key, _, value = arg.lstrip("+~").partition("=")
        if key.split(".")[0].split("@")[0] in COMPARED_KEYS:
            raise ConfigError(f"reproduce compares every learner of conf/reproduce.yaml on every scenario; "
                              f"{arg!r} would change that (use `flexilc run -m` for a sweep of your own)")
        if key == "output.histories" and value != "all":
            raise ConfigError(f"reproduce's report reads every trial's history; {arg!r} would drop them")
        if key == "trials":
            try:
                trials = int(value)
            except ValueError:
                raise ConfigError(f"trials must be an integer, got {value!r}") from None
            if trials < MIN_TRIALS:
                raise ConfigError(f"reproduce trials={trials}: the claims compare trials up to "
                                  f"{max(spec.shown_trials)}; a verdict from fewer than {MIN_TRIALS} trials means "
                                  "nothing, so it is refused")


def reproduce(out_dir: Path, extra: list[str]) -> tuple[Path, list, float]:
    """Run every section 6 preset as one Hydra multirun, then figures and report.md.

    The sweep runs on flexilc's launcher (``hydra/launcher=flexilc``: warm workers, one per core; the runs'
    files are the basic launcher's, bit for bit in their Parquet tables) unless ``extra`` names a launcher,
    and the figures are drawn one per core (:class:`flexilc.plots.trials.Drawing`) while this process judges the
    claims (:func:`flexilc.apps.report.judge`)."""
    started = time.perf_counter()
    spec = load_reproduce_config()
    check_reproduce_overrides(extra, spec)
    presets = section6_presets(spec)
    runs_dir = out_dir / "runs"
    launcher = [] if any(arg.startswith("hydra/launcher=") for arg in extra) else ["hydra/launcher=flexilc"]
    run_hydra(run_task, ["-m", *launcher, f"experiment={','.join(presets)}", f"hydra.sweep.dir={runs_dir}",
                            "hydra.sweep.subdir=${hydra.job.num}_${learner.name}_${scenario.name}",
                            "+hydra.callbacks.progress._target_=flexilc.cli.progress.RunProgress",
                            f"+hydra.callbacks.progress.total={len(presets)}", "hydra/hydra_logging=disabled",
                            "hydra/job_logging=disabled", *extra])
    runs = find_runs(runs_dir, report=skip_line)
    with Drawing(runs, spec.groups, list(spec.shown_trials), out_dir / "figures", workers=os.cpu_count() or 1) as drawing:
        report = judge(runs, spec.families, spec.threshold_rad, tuple(spec.tail_window_s), also_shown=spec.also_shown)
        files = drawing.files()
    wall = time.perf_counter() - started
    return write_report(out_dir, report, files, wall_s=wall), report.claims, wall

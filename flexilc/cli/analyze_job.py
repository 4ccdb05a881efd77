"""The job behind ``flexilc analyze``: compose like ``run``, analyse, write analysis.json and figures."""

from __future__ import annotations

import json
import sys
from pathlib import Path

from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig

from flexilc.analysis.robustness import RobustnessGrid
from flexilc.cli.progress import progress
from flexilc.experiment.experiment import Experiment

ANALYSIS_FILE = "analysis.json"


def scenario_note(scenario: str) -> str | None:
    """The line saying that ``analyze`` leaves the chosen scenario out, or None for ``nominal``."""
    if scenario == "nominal":
        return None
    return (f"  scenario={scenario} is not analysed: analyze uses the nominal plant, the exact initial state "
            f"and no noise (flexilc run simulates {scenario})")


def robustness_grid(node: DictConfig) -> RobustnessGrid | None:
    """``analyze.robustness`` as the grid of the robustness map, or None when it is not enabled."""
    if not node.enabled:
        return None
    return RobustnessGrid(params=tuple(node.params), factors=tuple(node.factors), pair=tuple(node.pair),
                          trials=node.trials)


def analyze_task(cfg: DictConfig) -> dict:
    """Hydra task function of ``flexilc analyze``; a progress bar on stderr follows ``output.progress``."""
    from flexilc.plots.analysis import frequency_map_figure, predicted_vs_simulated_figure, robustness_figure

    out_dir = Path(HydraConfig.get().runtime.output_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    exp = Experiment.from_config(cfg)
    for message in exp.warnings:  # as flexilc run prints them (an infeasible reference under plant.u_max, ...)
        print(f"flexilc: warning: {message}", file=sys.stderr)
    with progress(1, f"analyze {exp.keys['learner']}", cfg.output.progress, unit="step") as bar:

        def on_step(done: int, total: int, label: str) -> None:
            bar.total, bar.n = total + 1, done          # + 1: the figures
            bar.set_postfix_str(label)

        result = exp.analyze(on_step=on_step, robustness=robustness_grid(cfg.analyze.robustness))
        on_step(bar.total - 1, bar.total - 1, "figures")
        files = predicted_vs_simulated_figure(result, out_dir)
        if result.frequency_map is not None:
            files = frequency_map_figure(result, out_dir) + files
        if result.robustness is not None:
            files += robustness_figure(result.robustness, out_dir)
    if result.frequency_map is not None:
        eq8 = result.eq8_sum
        numbers = (f"eq. 8 sum = {eq8['value']:.4g} ({'holds' if eq8['holds'] else 'fails'}), "
                   f"spectral radius = {result.spectral_radius['value']:.6g}, ")
    else:
        numbers = "linearised nominal model, "
    payload = result.to_json(figures=files)
    (out_dir / ANALYSIS_FILE).write_text(json.dumps(payload, indent=2) + "\n")
    note = scenario_note(exp.keys["scenario"])
    print(f"flexilc analyze {result.learner}: {result.verdict}\n"
          f"  {numbers}monotonic bound = {result.bound_text}\n"
          f"  why: {result.reason}\n"
          + (f"{note}\n" if note else "")
          + (f"  robustness: {result.robustness['summary']} ({result.robustness['time_s']:.1f} s)\n"
             if result.robustness is not None else "")
          + f"  -> {out_dir / ANALYSIS_FILE} ({result.timings_s['total_s']:.1f} s)")
    return payload

"""The job behind ``flexilc analyze``: compose like ``run``, analyse, write analysis.json and figures."""

from __future__ import annotations

import json
from pathlib import Path

from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig

from flexilc.experiment import Experiment

ANALYSIS_FILE = "analysis.json"


def analyze_task(cfg: DictConfig) -> dict:
    """Hydra task function of ``flexilc analyze``."""
    from flexilc.plots.analysis import frequency_map_figure, predicted_vs_simulated_figure

    out_dir = Path(HydraConfig.get().runtime.output_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    exp = Experiment.from_config(cfg)
    result = exp.analyze()
    files = predicted_vs_simulated_figure(result, out_dir)
    if result.frequency_map is not None:
        files = frequency_map_figure(result, out_dir) + files
        eq8 = result.eq8_sum
        numbers = (f"eq. 8 sum = {eq8['value']:.4g} ({'holds' if eq8['holds'] else 'fails'}), "
                   f"spectral radius = {result.spectral_radius['value']:.6g}, ")
    else:
        numbers = "linearised nominal model, "
    payload = result.to_json(figures=files)
    (out_dir / ANALYSIS_FILE).write_text(json.dumps(payload, indent=2) + "\n")
    print(f"flexilc analyze {result.learner}: {result.verdict}\n"
          f"  {numbers}monotonic bound = {result.monotonic_bound['value']:.4g}\n"
          f"  why: {result.reason}\n"
          f"  -> {out_dir / ANALYSIS_FILE} ({result.timings_s['total_s']:.1f} s)")
    return payload

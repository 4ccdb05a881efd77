"""The job behind ``flexilc analyze``: compose like ``run``, analyse, write analysis.json and figures."""

from __future__ import annotations

import json
import warnings
from pathlib import Path

import numpy as np
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig

from flexilc.analysis.analyze import analyze
from flexilc.analysis.any_learner import analyze_any
from flexilc.config.build import build_run
from flexilc.learners import HigherOrderILC

ANALYSIS_FILE = "analysis.json"


def _jsonable(obj):
    if isinstance(obj, dict):
        return {k: _jsonable(v) for k, v in obj.items() if not k.startswith("_")}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, complex):
        return {"re": obj.real, "im": obj.imag}
    if isinstance(obj, np.ndarray):
        return _jsonable(obj.tolist())
    if isinstance(obj, np.generic):
        return obj.item()
    return obj


def analyze_task(cfg: DictConfig) -> dict:
    """Hydra task function of ``flexilc analyze``."""
    from flexilc.plots.analysis import frequency_map_figure, predicted_vs_simulated_figure

    out_dir = Path(HydraConfig.get().runtime.output_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        setup = build_run(cfg)
    if isinstance(setup.learner, HigherOrderILC):
        result = analyze(setup, trials=setup.trials)
        files = frequency_map_figure(result, out_dir) + predicted_vs_simulated_figure(result, out_dir)
        eq8 = result["eq8_sum"]
        numbers = (f"eq. 8 sum = {eq8['value']:.4g} ({'holds' if eq8['holds'] else 'fails'}), "
                   f"spectral radius = {result['spectral_radius']['value']:.6g}, ")
    else:
        result = analyze_any(setup, trials=setup.trials)
        files = predicted_vs_simulated_figure(result, out_dir)
        numbers = "linearised nominal model, "
    payload = _jsonable({**result, "figures": files})
    (out_dir / ANALYSIS_FILE).write_text(json.dumps(payload, indent=2) + "\n")
    print(f"flexilc analyze {result['learner']}: {result['verdict']}\n"
          f"  {numbers}monotonic bound = {result['monotonic_bound']['value']:.4g}\n"
          f"  why: {result['reason']}\n"
          f"  -> {out_dir / ANALYSIS_FILE} ({result['timings_s']['total_s']:.1f} s)")
    return payload

"""Figures of ``flexilc analyze``: the frequency map and predicted against simulated errors."""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from flexilc.analysis.result import AnalysisResult
from flexilc.plots.common import STYLE, log_y, save, trial_axis


def frequency_map_figure(result: AnalysisResult, out_dir: Path) -> list[str]:
    """Convergence factor against frequency at each configuration (eq. 7 learners)."""
    omega = result.omega
    with plt.rc_context(STYLE):
        fig, ax = plt.subplots(figsize=(7, 3.8), layout="constrained")
        for name, factor in result.factors.items():
            ax.semilogx(omega, factor, label=f"linearised at {name}")
        ax.axhline(1.0, color="k", lw=1, ls="--", label="unit line")
        worst = np.max(np.stack(list(result.factors.values())), axis=0)
        top = max(1.5, min(5.0, float(worst.max()) * 1.1))
        if np.any(worst > 1 + 1e-9):
            ax.fill_between(omega, 0, top, where=worst > 1 + 1e-9, color="tab:red", alpha=0.12, step="mid",
                            label="factor > 1 at some pose")
        w_ref = result.frequency_map["reference_band_rad_s"]
        ax.axvspan(omega[0], w_ref, color="tab:green", alpha=0.10, label=f"99 % of reference energy (ω ≤ {w_ref:.2g})")
        ax.set_xlabel("frequency ω (rad/s)")
        ax.set_ylabel("convergence factor (largest root modulus)")
        ax.set_title(f"{result.learner}: per-frequency convergence factor — {result.verdict}")
        ax.set_ylim(0, top)
        ax.legend(loc="best")
        return save(fig, out_dir, "frequency_map")


def predicted_vs_simulated_figure(result: AnalysisResult, out_dir: Path) -> list[str]:
    """Predicted (linear model) and simulated error norm against trial, log axis."""
    pred, sim = result.predicted_norm, result.simulated_norm
    with plt.rc_context(STYLE):
        fig, ax = plt.subplots(figsize=(6, 3.6), layout="constrained")
        ax.semilogy(np.arange(1, len(pred) + 1), pred, "o-", ms=3, label="lifted linear model (predicted)")
        ax.semilogy(np.arange(1, len(sim) + 1), sim, "x--", ms=4, label="nonlinear simulation")
        trial_axis(ax)
        ax.set_ylabel("‖e_q,k‖₂ over the trial (rad)")
        log_y(ax)
        ax.set_title(f"{result.learner}: error norm per trial, nominal plant")
        ax.legend()
        return save(fig, out_dir, "predicted_vs_simulated")

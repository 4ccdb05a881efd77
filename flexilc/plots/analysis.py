"""Figures of ``flexilc analyze``: the frequency map and predicted against simulated errors."""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from flexilc.analysis.result import AnalysisResult
from flexilc.analysis.robustness import along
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


#: Line colours of the robustness map's parameters, apart from the verdicts' green, orange and red.
PARAM_COLOURS = ["tab:blue", "tab:purple", "tab:brown", "tab:gray", "tab:cyan", "tab:pink", "tab:olive"]
#: How each verdict of the robustness map is drawn: marker, colour, legend text.
VERDICT_MARKS = {"converges monotonically": ("o", "tab:green", "monotonic"),
                 "converges asymptotically with transient growth": ("^", "tab:orange", "asymptotic (transient growth)"),
                 "does not converge": ("X", "tab:red", "does not converge")}


def robustness_figure(robustness: dict, out_dir: Path) -> list[str]:
    """The robustness map (``analysis.json``'s ``robustness``, :mod:`flexilc.analysis.robustness`): the predicted
    error ratio per trial against each parameter's factor (log axis), the marker giving the verdict; with a
    ``pair``, a second panel over both factors. A point whose first trial or learning diverged sits on the top edge."""
    points, pair = robustness["points"], robustness["pair"]
    with plt.rc_context(STYLE):
        fig, axes = plt.subplots(1, 2 if pair else 1, figsize=(11 if pair else 6.5, 3.8), layout="constrained",
                                 squeeze=False)
        ax = axes[0, 0]
        for param, colour in zip(robustness["params"], PARAM_COLOURS * len(robustness["params"]), strict=False):
            line = along(points, param)
            f = np.array([a for a, _ in line])
            ratio = np.array([np.nan if p["ratio_per_trial"] is None else p["ratio_per_trial"] for _, p in line])
            ax.semilogx(f, ratio, "-", color=colour, lw=1.2, label=param)
            for x, (_, p), r in zip(f, line, ratio, strict=True):
                marker, fill, _ = VERDICT_MARKS[p["verdict"]]
                if np.isfinite(r):
                    ax.plot(x, r, marker, color=fill, mec=colour, ms=7, mew=1.2)
                else:
                    ax.plot(x, 0.97, marker, color=fill, ms=8, transform=ax.get_xaxis_transform(), clip_on=False)
        for marker, colour, text in VERDICT_MARKS.values():
            ax.plot([], [], marker, color=colour, ls="none", label=text)
        ax.axhline(1.0, color="k", lw=1, ls="--")
        factors = robustness["factors"]
        ax.set_xticks(factors, [f"×{f:g}" for f in factors])
        ax.minorticks_off()
        ax.set_xlabel("true parameter / nominal (the learner keeps its nominal model)")
        ax.set_ylabel(f"predicted ratio per trial, (‖e_K‖/‖e_1‖)^(1/(K−1)), K = {robustness['trials']}")
        ax.set_title(f"{robustness['learner']}: robustness map (linearised)")
        ax.legend(loc="best")
        if pair:
            _pair_panel(axes[0, 1], robustness)
        return save(fig, out_dir, "robustness_map")


def _pair_panel(ax: plt.Axes, robustness: dict) -> None:
    """The ``pair``'s 2-D grid: each point at its two factors, coloured by the ratio per trial, marked by verdict."""
    a, b = robustness["pair"]
    grid = [p for p in robustness["points"] if set(p["factors"]) <= {a, b}]
    ratios = [p["ratio_per_trial"] for p in grid if p["ratio_per_trial"] is not None]
    norm = plt.Normalize(min(ratios, default=0.0), max(ratios, default=1.0))
    for verdict, (marker, _, _) in VERDICT_MARKS.items():
        chosen = [p for p in grid if p["verdict"] == verdict]
        if not chosen:
            continue
        x = [p["factors"].get(a, 1.0) for p in chosen]
        y = [p["factors"].get(b, 1.0) for p in chosen]
        c = [np.nan if p["ratio_per_trial"] is None else p["ratio_per_trial"] for p in chosen]
        art = ax.scatter(x, y, c=c, marker=marker, s=90, cmap="viridis", norm=norm, edgecolors="k", plotnonfinite=True)
    ax.set_xscale("log")
    ax.set_yscale("log")
    factors = robustness["factors"]
    ax.set_xticks(factors, [f"×{f:g}" for f in factors])
    ax.set_yticks(factors, [f"×{f:g}" for f in factors])
    ax.minorticks_off()
    ax.set_xlabel(f"{a} / nominal")
    ax.set_ylabel(f"{b} / nominal")
    ax.set_title(f"{a} and {b} together")
    ax.figure.colorbar(art, ax=ax, label="predicted ratio per trial (markers: the verdicts, as on the left)")

"""Sweep figures from a collected sweep (``flexilc collect``): the final error against each swept
parameter, and the convergence of each learner over its jobs."""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from flexilc.io.schema import COLLECTED_SUMMARY, JOBS, read_table
from flexilc.plots.common import STYLE, log_y, save, scenarios_text, trial_axis


def render_sweep(jobs_file: Path, summary_file: Path, swept: list[str], out_dir: Path) -> list[str]:
    """``final_error_vs_<key>`` for each swept key and ``convergence_by_learner``; returns the file names."""
    jobs, summary = read_table(jobs_file, JOBS).to_pandas(), read_table(summary_file, COLLECTED_SUMMARY).to_pandas()
    files = []
    for key in swept:
        files += final_error_figure(jobs, key, out_dir)
    files += convergence_by_learner(summary, out_dir)
    return [f for f in files if f.endswith(".png")] + [f for f in files if f.endswith(".pdf")]


def final_error_figure(jobs: pd.DataFrame, key: str, out_dir: Path) -> list[str]:
    """Worst-joint max|e_q| at each job's last trial against the swept ``key`` (log scale), one colour
    per learner; diverged jobs are red crosses at the top of the axis."""
    done = jobs[jobs.status.isin(["complete", "diverged"]) & jobs.final_max_abs_e_q.notna()]
    numeric = pd.api.types.is_numeric_dtype(jobs[key]) and not pd.api.types.is_bool_dtype(jobs[key])
    levels = sorted(jobs[key].dropna().unique(), key=str) if not numeric else None
    position = (lambda v: v) if numeric else (lambda v: levels.index(v))
    with plt.rc_context(STYLE):
        fig, ax = plt.subplots(figsize=(6, 3.6), layout="constrained")
        complete = done[done.status == "complete"]
        for i, (learner, group) in enumerate(complete.groupby("learner", sort=True)):
            group = group.sort_values(key)
            x = np.array([position(v) for v in group[key]], dtype=float)
            ax.semilogy(x, group.final_max_abs_e_q, "o" if not numeric or len(group) < 3 else "o-", color=f"C{i}",
                        ms=3.5, lw=1, label=f"{learner} ({_jobs(len(group))})")
        diverged = jobs[jobs.status == "diverged"]
        if len(diverged):
            top = complete.final_max_abs_e_q.max() if len(complete) else 1.0
            ax.semilogy([position(v) for v in diverged[key]], np.full(len(diverged), 3 * top), "x", color="red",
                        ms=7, label=f"diverged ({_jobs(len(diverged))})")
        if not numeric:
            ax.set_xticks(range(len(levels)), [str(v) for v in levels], rotation=30 if len(levels) > 4 else 0)
        ax.set_xlabel(key)
        ax.set_ylabel("max|e_q| at the last trial, worst joint (rad)")
        log_y(ax)
        ax.set_title(f"final error against {key} — {scenarios_text(jobs.scenario.dropna())}")
        ax.legend(loc="best")
        return save(fig, out_dir, f"final_error_vs_{key.replace('/', '-')}")


def convergence_by_learner(summary: pd.DataFrame, out_dir: Path) -> list[str]:
    """Per learner: median over its jobs of the worst-joint max|e_q| against trial, shaded from the
    lowest to the highest job (log scale)."""
    worst = summary.groupby(["learner", "job", "trial"], observed=True).max_abs_e_q.max().reset_index()
    with plt.rc_context(STYLE):
        fig, ax = plt.subplots(figsize=(6, 3.6), layout="constrained")
        for i, (learner, group) in enumerate(worst.groupby("learner", sort=True)):
            by_trial = group.groupby("trial").max_abs_e_q
            k = np.array(sorted(group.trial.unique()))
            ax.fill_between(k, by_trial.min().loc[k], by_trial.max().loc[k], color=f"C{i}", alpha=0.2, lw=0)
            ax.semilogy(k, by_trial.median().loc[k], "-o", color=f"C{i}", ms=2.5,
                        label=f"{learner} ({_jobs(group.job.nunique())})")
        trial_axis(ax)
        ax.set_ylabel("max|e_q|, worst joint (rad)")
        log_y(ax)
        ax.set_title(f"convergence by learner — {scenarios_text(summary.scenario.dropna())}\n"
                     "median over jobs, band from lowest to highest")
        ax.legend(loc="best")
        return save(fig, out_dir, "convergence_by_learner")


def _jobs(n: int) -> str:
    return f"{n} job" if n == 1 else f"{n} jobs"

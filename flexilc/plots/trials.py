"""The paper's comparison figures from saved runs: e_q(t) for selected trials (Figs 3–8),
and error against trial number for both orders on one axis; and the motor torque per trial against
the drives' limits (peak commanded |u| and the saturated fraction)."""

from __future__ import annotations

import multiprocessing
from concurrent.futures import ProcessPoolExecutor
from functools import partial
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from flexilc.experiment.saved import SavedRun
from flexilc.io.schema import TORQUE_COLUMNS
from flexilc.plots.common import STYLE, log_y, save, trial_axis


def error_time_figure(runs: list[SavedRun], trials: list[int], out_dir: Path, stem: str) -> list[str]:
    """Rows: joints; columns: runs (e.g. first and third order). Shared y-scale per row. Each run shows
    the ``trials`` it kept and its last trial, whichever number that is."""
    n_joints = int(runs[0].summary.joint.max())
    with plt.rc_context(STYLE):
        fig, axes = plt.subplots(n_joints, len(runs), figsize=(4.2 * len(runs), 2.6 * n_joints),
                                 sharex=True, sharey="row", squeeze=False, layout="constrained")
        cmap = plt.get_cmap("viridis")
        for c, run in enumerate(runs):
            df = run.e_q
            present = set(df.trial.unique())  # output.histories=last keeps the last trial only
            shown = sorted({k for k in trials if k in present} | {int(df.trial.max())})
            for r in range(n_joints):
                ax = axes[r, c]
                for idx, k in enumerate(shown):
                    sel = df[(df.trial == k) & (df.joint == r + 1)]
                    ax.plot(sel.t, sel.e_q, lw=1, color=cmap(idx / max(1, len(shown) - 1)), label=f"trial {k}")
                ax.axhline(0, color="k", lw=0.5)
                if r == 0:
                    ax.set_title(f"{run.learner} — {run.scenario}")
                if c == 0:
                    ax.set_ylabel(f"e_q{r + 1} = q{r + 1},d − q{r + 1} (rad)")
                if r == n_joints - 1:
                    ax.set_xlabel("time t (s)")
        axes[0, -1].legend(loc="best", ncol=2)
        return save(fig, out_dir, stem)


#: The most learners a convergence figure's title names; over that it counts them (a title naming all six of
#: reproduce's ran under the legend at the figure's top right).
TITLE_NAMES = 3


def convergence_figure(runs: list[SavedRun], out_dir: Path, stem: str) -> list[str]:
    """max|e_q| and RMS e_q against trial, log scale, every run (and joint) on one axis."""
    with plt.rc_context(STYLE):
        fig, axes = plt.subplots(1, 2, figsize=(9, 3.4), sharex=True, layout="constrained")
        styles = ["-", "--", ":", "-."]
        for i, run in enumerate(runs):
            s = run.summary
            color = f"C{i}"
            for j, joint in enumerate(sorted(s.joint.unique())):
                sj = s[s.joint == joint].sort_values("trial")
                axes[0].semilogy(sj.trial, sj.max_abs_e_q, styles[j % 4], color=color, marker="o", ms=2.5,
                                 label=f"{run.learner}, joint {joint}")
                axes[1].semilogy(sj.trial, sj.rms_e_q, styles[j % 4], color=color, marker="o", ms=2.5)
        axes[0].set_ylabel("max over t of |e_q| (rad)")
        axes[1].set_ylabel("RMS over t of e_q (rad)")
        for ax in axes:
            trial_axis(ax)
            log_y(ax)
        named = ", ".join(run.learner for run in runs) if len(runs) <= TITLE_NAMES else f"{len(runs)} learners"
        fig.suptitle(f"convergence of {named} — scenario {runs[0].scenario}")  # the legend names them all
        fig.legend(loc="outside right upper")
        return save(fig, out_dir, stem)


def limited(run: SavedRun) -> bool:
    """Whether the run's drives had a torque limit: its summary has the torque columns (runs saved before
    them have none) and a finite u_max."""
    return all(c in run.summary for c in TORQUE_COLUMNS) and bool(np.isfinite(run.summary.u_max).any())


def torque_figure(runs: list[SavedRun], out_dir: Path, stem: str) -> list[str]:
    """Columns: joints. Top: the peak commanded |u| of each trial (N·m) against the drive's limit u_max
    (dashed, where a joint has one); bottom: the fraction of each trial's samples where |u| > u_max (%). Only
    the ``runs`` whose drives had a limit (:func:`limited`) are drawn; without any, no figure (no file)."""
    runs = [run for run in runs if limited(run)]
    if not runs:
        return []
    n_joints = int(runs[0].summary.joint.max())
    with plt.rc_context(STYLE):
        fig, axes = plt.subplots(2, n_joints, figsize=(4.2 * n_joints, 5.0), sharex=True, squeeze=False,
                                 layout="constrained")
        for i, run in enumerate(runs):
            s = run.summary
            for j in range(n_joints):
                sj = s[s.joint == j + 1].sort_values("trial")
                axes[0, j].plot(sj.trial, sj.max_abs_u, color=f"C{i}", marker="o", ms=2.5, label=run.learner)
                axes[1, j].plot(sj.trial, 100 * sj.sat_frac, color=f"C{i}", marker="o", ms=2.5)
                limit = float(sj.u_max.iloc[0])
                if np.isfinite(limit):
                    axes[0, j].axhline(limit, color=f"C{i}", ls="--", lw=1, label=f"u_max = {limit:g} N·m")
        for j in range(n_joints):
            axes[0, j].set_title(f"joint {j + 1}")
            axes[0, j].set_ylabel(f"peak commanded |u{j + 1}| (N·m)")
            axes[1, j].set_ylabel(f"samples with |u{j + 1}| > u_max (%)")
            axes[0, j].set_ylim(bottom=0)
            axes[1, j].set_ylim(bottom=0)
            trial_axis(axes[1, j])
        axes[0, -1].legend(loc="best")
        fig.suptitle(f"motor torque against the drives' limits — scenario {runs[0].scenario}")
        return save(fig, out_dir, stem)


#: The fewest figures per worker process for which :func:`render_all` starts a pool.
POOL_MIN_FIGURES = 2


def figure_tasks(runs: list[SavedRun], families: dict[str, list[str]], trials: list[int]) -> list[tuple]:
    """The figures of :func:`render_all` in order, each as ``(draw, stem)``: ``draw(out_dir, stem)`` saves it
    (and returns no file for a torque figure of runs without torque limits). Reads no table: what a figure
    shows is read where it is drawn."""
    tasks = []
    by_scenario: dict[str, dict[str, SavedRun]] = {}
    for run in runs:
        by_scenario.setdefault(run.scenario, {})[run.learner] = run
    for scenario, learners in sorted(by_scenario.items()):
        groups = {name: [learners[m] for m in members if m in learners] for name, members in families.items()}
        grouped = {m for g in groups.values() for m in (r.learner for r in g)}
        groups.update({name: [run] for name, run in learners.items() if name not in grouped})
        for name, group in groups.items():
            if not group:
                continue
            name = name if len(group) > 1 else group[0].learner  # one learner of a family: named after it
            with_errors = [run for run in group if run.histories != "summary"]
            if with_errors:
                tasks.append((partial(error_time_figure, with_errors, trials), f"errors_{scenario}_{name}"))
            tasks.append((partial(convergence_figure, group), f"convergence_{scenario}_{name}"))
            tasks.append((partial(torque_figure, group), f"torque_{scenario}_{name}"))
        shown = [group for group in groups.values() if group]
        if len(shown) > 1:  # every learner of the scenario on one log axis
            tasks.append((partial(convergence_figure, [run for group in shown for run in group]),
                          f"convergence_{scenario}_all"))
    return tasks


def _draw(task: tuple, out_dir: Path) -> list[str]:
    """Draw and save one figure task of :func:`figure_tasks`; its file names."""
    draw, stem = task
    return draw(out_dir, stem)


class Drawing:
    """The figures of :func:`render_all`, drawn while the caller goes on: ``with Drawing(...) as drawing:``, other
    work, then ``drawing.files()`` waits for them and returns the written file names (PNGs first, then PDFs, in
    the order of :func:`figure_tasks`).

    ``workers`` > 1 draws them in that many processes, started at once (matplotlib's text layout makes a figure
    about 0.5 s of CPU, so the 21 of ``flexilc reproduce`` take 10 s on one core); each loads its runs' tables
    itself, and starting them costs about a second (each imports matplotlib and flexilc), so a pool is used
    for at least :data:`POOL_MIN_FIGURES` figures per worker; otherwise ``files()`` draws them one after
    another. The files are the same either way; a failed write raises in ``files()``. The drawing keeps
    copies of the runs of its own (a :class:`SavedRun` keeps the tables it has read, and a task is pickled
    when a worker takes it), so the caller may read the same runs meanwhile. Leaving the block waits for the
    figures being drawn and drops those not started.
    """

    def __init__(self, runs: list[SavedRun], families: dict[str, list[str]], trials: list[int], out_dir: Path,
                 workers: int = 1):
        self.tasks = figure_tasks([SavedRun(run.path, run.info) for run in runs], families, trials)
        self.out_dir, self.pool, self.pending = out_dir, None, []
        workers = min(workers, len(self.tasks) // POOL_MIN_FIGURES)
        if workers > 1:
            # forkserver: the calling process may hold threads (Rerun's) that make a plain fork hang now and then
            methods = multiprocessing.get_all_start_methods()
            context = multiprocessing.get_context("forkserver" if "forkserver" in methods else "spawn")
            self.pool = ProcessPoolExecutor(max_workers=workers, mp_context=context)
            self.pending = [self.pool.submit(_draw, task, out_dir) for task in self.tasks]

    def files(self) -> list[str]:
        """The written file names, once every figure is drawn."""
        if self.pool is None:
            drawn = [_draw(task, self.out_dir) for task in self.tasks]
        else:
            drawn = [future.result() for future in self.pending]
        files = [f for names in drawn for f in names]
        return [f for f in files if f.endswith(".png")] + [f for f in files if f.endswith(".pdf")]

    def __enter__(self) -> Drawing:
        return self

    def __exit__(self, *exc) -> None:
        if self.pool is not None:
            self.pool.shutdown(wait=True, cancel_futures=True)


def render_all(runs: list[SavedRun], families: dict[str, list[str]], trials: list[int], out_dir: Path,
               workers: int = 1) -> list[str]:
    """Per scenario and family (learners compared on one figure): both figures, named
    ``errors_<scenario>_<family>`` and ``convergence_<scenario>_<family>``, and the torque figure
    ``torque_<scenario>_<family>`` of the runs whose drives had a torque limit. A learner in no family,
    or the only one of its family among ``runs`` (a single run), gets figures named after it
    (``errors_nominal_first_order``). Returns the written file names; ``workers`` as :class:`Drawing` has them."""
    with Drawing(runs, families, trials, out_dir, workers) as drawing:
        return drawing.files()

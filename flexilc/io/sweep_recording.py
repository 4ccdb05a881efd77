"""sweep.rrd: every job of a collected sweep on one Rerun view, so a reviewer compares them at a glance.

``flexilc collect`` writes it beside jobs.parquet and summary.parquet; ``flexilc view SWEEP``
opens it with the jobs' own recordings.

Layout
------
``log10_{max_abs,rms}_e_q/job_<n>``
    log10 of the worst joint's max_t|e_q| and RMS e_q (rad) of job n against the ``trial``
    sequence timeline, one line per job named ``job n: <swept key>=<value>, …`` (lower is a
    smaller error; Rerun's plots have no log axis, so the log is taken here).
``jobs``
    A static text table of every job: number, the colour of its lines, swept values, learner,
    scenario, status, trials and the final max|e_q| (the key of the lines when the legend would
    cover them, or has too many entries).

The recording's application id is :data:`APPLICATION_ID`, not the runs' one: Rerun keeps one
default blueprint per application, and this recording's (on the ``trial`` timeline) must not
replace the runs' (on ``time``).
"""

from __future__ import annotations

import math
import uuid
from pathlib import Path

import numpy as np
import pandas as pd
import rerun as rr
import rerun.blueprint as rrb
from matplotlib import colormaps

from flexilc.io.atomic import PipedFile
from flexilc.io.rerun_log import finish, save_to
from flexilc.io.text_table import aligned

SWEEP_RRD = "sweep.rrd"
APPLICATION_ID = "flexilc_sweep"
METRICS = {"max_abs_e_q": "max|e_q|", "rms_e_q": "RMS e_q"}
#: matplotlib's tab10, in its order, by name.
COLOR_NAMES = ("blue", "orange", "green", "red", "purple", "brown", "pink", "grey", "olive", "cyan")
LEGEND_MAX_JOBS = len(COLOR_NAMES)  # the colours repeat beyond; the table and the hover tooltip name every job


def job_label(job: pd.Series, swept: list[str]) -> str:
    """``job 2: learner=gradient, seed=3`` (``job 2: gradient · nominal`` when nothing is swept)."""
    values = ", ".join(f"{key}={job[key]}" for key in swept) or f"{job.learner} · {job.scenario}"
    return f"job {_text(job.job) or job.dir}: {values}"


def job_colors(n_jobs: int) -> np.ndarray:
    """One RGB colour per job, shape (n_jobs, 3), uint8: matplotlib's tab10 (:data:`COLOR_NAMES`), repeated."""
    return (colormaps["tab10"](np.arange(n_jobs) % len(COLOR_NAMES))[:, :3] * 255).round().astype(np.uint8)


def jobs_text(jobs: pd.DataFrame, swept: list[str], title: str) -> str:
    """The text table of the ``jobs`` recording entity (see the module docstring)."""
    own = [k for k in swept if k not in ("learner", "scenario")]
    rows = [("job", "colour", *own, "learner", "scenario", "status", "trials", "final max|e_q| (rad)")]
    for i, (_, job) in enumerate(jobs.iterrows()):
        final = job.final_max_abs_e_q
        rows.append((_text(job.job), COLOR_NAMES[i % len(COLOR_NAMES)], *[job[k] for k in own], job.learner,
                     job.scenario, job.status, _text(job.trials_completed), "" if _missing(final) else f"{final:.4g}"))
    return "\n".join([title, "", *aligned(rows, right=(0, len(rows[0]) - 2, len(rows[0]) - 1))])


def blueprint(n_jobs: int, sources: bool = False) -> rrb.Blueprint:
    """Both metrics of every job on the ``trial`` timeline, beside the table of the jobs; ``sources``
    opens the left panel on the list of recordings (several opened together)."""
    legend = rrb.PlotLegend(visible=n_jobs <= LEGEND_MAX_JOBS)
    views = [rrb.TimeSeriesView(name=f"log10 {label} per trial, worst joint (rad): lower = smaller error",
                                origin=f"/log10_{metric}", plot_legend=legend) for metric, label in METRICS.items()]
    table = rrb.TextDocumentView(origin="/jobs", name="jobs of the sweep",
                                 format_options=rrb.archetypes.TextDocumentFormat(monospace=True, word_wrap=False))
    return rrb.Blueprint(
        rrb.Horizontal(rrb.Vertical(*views), table, column_shares=[3, 2]),
        rrb.BlueprintPanel(state="expanded" if sources else "collapsed"),
        rrb.SelectionPanel(state="collapsed"),
        rrb.TimePanel(timeline="trial", state="collapsed", play_state="paused"),
    )


def write_sweep_recording(path: Path, jobs: pd.DataFrame, summary: pd.DataFrame, swept: list[str],
                          title: str) -> Path:
    """Write sweep.rrd at ``path`` (under a temporary name until complete) and return ``path``; a
    failed write raises :class:`~flexilc.errors.OutputError` naming it (:func:`~flexilc.io.rerun_log.finish`).

    Parameters
    ----------
    path : Path
        The file to write.
    jobs : DataFrame
        jobs.parquet of the sweep (one row per job; ``flexilc.apps.collect``).
    summary : DataFrame
        The collected summary.parquet: ``job``, ``trial``, ``joint``, ``max_abs_e_q``, ``rms_e_q`` (rad).
    swept : list of str
        The swept keys (columns of ``jobs``), which name each job's line.
    title : str
        The recording's name and the table's heading.
    """
    file = PipedFile(path)
    rec = rr.RecordingStream(application_id=APPLICATION_ID, recording_id=uuid.uuid4())
    width = len(str(len(jobs)))
    try:
        save_to(rec, file, default_blueprint=blueprint(len(jobs)))
        rec.send_recording_name(title)
        rec.log("jobs", rr.TextDocument(jobs_text(jobs, swept, title), media_type=rr.MediaType.TEXT), static=True)
        worst = summary.groupby(["job", "trial"], observed=True)[list(METRICS)].max().reset_index()
        for i, ((_, job), color) in enumerate(zip(jobs.iterrows(), job_colors(len(jobs)), strict=True)):
            rows = worst[worst.job == job.job].sort_values("trial")
            if rows.empty:
                continue  # not started or unreadable: the table says so
            trial = rr.TimeColumn("trial", sequence=rows.trial.to_numpy())
            for metric in METRICS:
                ent = f"log10_{metric}/job_{i:0{width}d}"  # the row of jobs.parquet
                rec.log(ent, rr.SeriesLines(names=job_label(job, swept), colors=color, widths=2.0), static=True)
                with np.errstate(divide="ignore"):
                    log10 = np.maximum(np.log10(rows[metric].to_numpy(dtype=float)), -16.0)
                rec.send_columns(ent, indexes=[trial], columns=rr.Scalars.columns(scalars=log10))
        return finish(rec, file)
    except BaseException:
        rec.disconnect()
        file.discard()
        raise


def _missing(value) -> bool:
    return value is None or (isinstance(value, float) and math.isnan(value))


def _text(value) -> str:
    return "" if _missing(value) else str(int(value))

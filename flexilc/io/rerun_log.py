"""run.rrd: every trial on a Rerun timeline, with a default blueprint that opens on data.

Layout
------
``trials/<signal>/joint_<j>/<k>``
    One entity per signal, joint j and trial k (1-based, zero-padded) on the within-trial
    ``time`` timeline (s); signals q (rad), dq (rad/s), e_q, e_dq, e_ddq, v and u (N·m).
    Each series is named ``trial k · joint j`` and coloured by trial with the figures'
    colour map (viridis, trial 1 dark blue to the last trial yellow).
``reference/q_d/joint_<j>``
    The desired link angle q_d (rad) on ``time``, logged once (it is the same in every trial).
``per_trial/log10_{max_abs,rms}_e_q/joint_<j>``
    Static bar charts over the trial number of log10 max_t|e_q| and log10 RMS e_q (rad).
    Static data shows whatever timeline is active, so the metrics are visible the moment
    the recording opens on ``time`` (Rerun 0.41 has one active timeline for all views and no
    per-view timeline; a scalar series on ``trial`` would be empty there).
``metrics/{max_abs_e_q,rms_e_q}/joint_<j>``
    The same metrics as scalar series on the ``trial`` sequence timeline.
``at_trial/e_q/joint_<j>``
    e_q(t) of trial k as a bar chart at ``trial = k``: on the ``trial`` timeline this view
    follows the cursor, so a reviewer steps through the trials one at a time.

The default blueprint opens on the ``time`` timeline in the tab "errors": one column per joint,
e_qj of every trial above the per-trial bar charts of that joint. Further tabs: "inputs" (v and
u), "tracking" (q of every trial against q_d), "rates" (e_dq, e_ddq), and "step", whose views
are on the ``trial`` timeline (switch the time panel to ``trial`` and step with the arrow keys).

An explicit :class:`rerun.RecordingStream` is used (no global Rerun state), so writing
works inside launcher worker processes. Each recording has its own recording id, so that
several runs opened together stay separate recordings in one viewer.
"""

from __future__ import annotations

import uuid
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import rerun as rr
import rerun.blueprint as rrb
from matplotlib import colormaps

from flexilc.errors import ConfigError
from flexilc.history import SIGNALS, History
from flexilc.io.atomic import AtomicFile

RRD_FILE = "run.rrd"
TRIAL_SERIES = ("q", "dq", "e_q", "e_dq", "e_ddq", "v", "u")
APPLICATION_ID = "flexilc"
REFERENCE_COLOR = [230, 60, 60]
BAR_COLOR = [31, 119, 180]
JOINT_COLORS = ([31, 119, 180], [255, 127, 14], [44, 160, 44], [214, 39, 40])  # matplotlib C0..C3
LEGEND_MAX_TRIALS = 10
TABS = ("errors", "inputs", "tracking", "rates", "step")


def trial_label(trial: int, n_trials: int) -> str:
    """Zero-padded trial number, as used in entity paths (at least 3 digits)."""
    return f"{trial:0{max(3, len(str(n_trials)))}d}"


def trial_path(series: str, joint: int, trial: int, n_trials: int) -> str:
    """Entity path of one series of one joint (1-based) in one trial (1-based)."""
    return f"trials/{series}/joint_{joint}/{trial_label(trial, n_trials)}"


def trial_colors(n_trials: int) -> np.ndarray:
    """One RGB colour per trial, shape (K, 3), uint8: viridis from trial 1 to trial K."""
    s = np.linspace(0.0, 1.0, n_trials) if n_trials > 1 else np.zeros(1)
    return (colormaps["viridis"](s)[:, :3] * 255).round().astype(np.uint8)


def trial_series(history: History) -> dict[str, np.ndarray]:
    """The per-trial logged series, each of shape (K, N, n)."""
    n = history.n_joints
    out = {"q": history.x[:, :, :n], "dq": history.x[:, :, n:2 * n], "v": history.v, "u": history.u}
    for i, name in enumerate(SIGNALS):
        out[name] = history.errors[:, i]
    return out


def _series_view(name: str, origin: str, legend: bool, extra: Sequence[str] = ()) -> rrb.TimeSeriesView:
    """A time-series view of ``origin/**`` (and the exact paths ``extra``)."""
    return rrb.TimeSeriesView(name=name, origin=origin, contents=["$origin/**", *extra],
                              plot_legend=rrb.PlotLegend(visible=legend))


def check_tab(tab: str) -> None:
    """Refuse a tab name that is not one of ``TABS``."""
    if tab not in TABS:
        raise ConfigError(f"unknown tab {tab!r}; choose one of {', '.join(TABS)}")


def blueprint(n_joints: int, n_trials: int, tab: str = TABS[0]) -> rrb.Blueprint:
    """The default blueprint; every entity filter is a trailing ``/**`` or an exact path.

    Parameters
    ----------
    n_joints, n_trials : int
        Shape of the run. Legends (one entry per trial) are shown up to
        ``LEGEND_MAX_TRIALS`` trials; beyond, the hover tooltip still names each curve's trial.
    tab : str
        The tab that opens, one of ``TABS``; the step tab opens on the ``trial`` timeline,
        the others on ``time``.
    """
    check_tab(tab)
    joints = range(1, n_joints + 1)
    legend = n_trials <= LEGEND_MAX_TRIALS
    no_legend = rrb.PlotLegend(visible=False)

    def per_joint(title: str, signal: str, unit: str) -> list[rrb.TimeSeriesView]:
        return [_series_view(f"{title}{j} of every trial ({unit})", f"/trials/{signal}/joint_{j}", legend)
                for j in joints]

    e_q_views = per_joint("e_q", "e_q", "rad")
    errors = rrb.Horizontal(
        *[rrb.Vertical(
            e_q_views[j - 1],
            rrb.Horizontal(*[rrb.BarChartView(name=f"log10 {label}{j} per trial (rad)",
                                              origin=f"/per_trial/log10_{metric}/joint_{j}", plot_legend=no_legend)
                             for metric, label in (("max_abs_e_q", "max|e_q"), ("rms_e_q", "RMS e_q"))]),
            row_shares=[3, 2]) for j in joints],
        name=TABS[0],
    )
    inputs = rrb.Vertical(rrb.Horizontal(*per_joint("v", "v", "N·m")), rrb.Horizontal(*per_joint("u", "u", "N·m")),
                          name=TABS[1])
    tracking = rrb.Horizontal(
        *[_series_view(f"q{j} of every trial and q_d{j} (red) (rad)", f"/trials/q/joint_{j}", legend,
                       [f"/reference/q_d/joint_{j}"]) for j in joints],
        name=TABS[2])
    rates = rrb.Vertical(rrb.Horizontal(*per_joint("e_dq", "e_dq", "rad/s")),
                         rrb.Horizontal(*per_joint("e_ddq", "e_ddq", "rad/s²")), name=TABS[3])
    step = rrb.Vertical(
        rrb.Horizontal(*[rrb.BarChartView(name=f"e_q{j} of the trial at the cursor (rad)",
                                          origin=f"/at_trial/e_q/joint_{j}", plot_legend=no_legend) for j in joints]),
        rrb.Horizontal(rrb.TimeSeriesView(name="max|e_q| per trial (rad)", origin="/metrics/max_abs_e_q"),
                       rrb.TimeSeriesView(name="RMS e_q per trial (rad)", origin="/metrics/rms_e_q")),
        name=TABS[4],
    )
    return rrb.Blueprint(
        rrb.Tabs(errors, inputs, tracking, rates, step, active_tab=TABS.index(tab)),
        rrb.BlueprintPanel(state="collapsed"),
        rrb.SelectionPanel(state="collapsed"),
        rrb.TimePanel(timeline="trial" if tab == TABS[4] else "time", state="collapsed", play_state="paused"),
    )


#: Recordings of at most this many trials get an RRD footer (see :class:`RecordingWriter`).
FOOTER_MAX_TRIALS = 100


class RecordingWriter:
    """run.rrd of a run, written one trial at a time (Rerun streams to the file as it is logged).

    Parameters
    ----------
    out_dir : Path
        Run directory; the file is ``.run.rrd.partial`` until :meth:`close` renames it.
    keys : dict
        Run keys ``learner``, ``scenario``, ``seed``; they and the directory name make the
        recording's name shown in the viewer.
    t : ndarray, shape (N,)
        Sample times, s.
    reference : ndarray, shape (3, N, n)
        q_d, dq_d, ddq_d.
    n_trials : int
        Trials planned (trial paths are padded and coloured for this many). Up to
        :data:`FOOTER_MAX_TRIALS` the file gets Rerun's footer (a chunk index for fast random
        access, which ``rerun rrd verify`` checks); beyond, none: the footer's index is held in memory
        until the end and would grow by about 0.2 MB per trial (``rerun rrd optimize`` adds one later).
    """

    def __init__(self, out_dir: Path, keys: dict, t: np.ndarray, reference: np.ndarray, n_trials: int):
        out_dir = Path(out_dir)
        self.file = AtomicFile(out_dir / RRD_FILE)
        self.t, self.n, self.n_trials = t, reference.shape[2], n_trials
        self.rec = rr.RecordingStream(application_id=APPLICATION_ID, recording_id=uuid.uuid4())
        self.footer = n_trials <= FOOTER_MAX_TRIALS
        self.rec.save(self.file.tmp, default_blueprint=blueprint(self.n, n_trials), write_footer=self.footer)
        self.rec.send_recording_name(f"{keys['learner']} · {keys['scenario']} · seed {keys['seed']} · {out_dir.name}")
        self.colors = trial_colors(n_trials)
        self.time = rr.TimeColumn("time", duration=t)
        self.bar_width = np.full(t.shape, t[1] - t[0] if t.size > 1 else 1.0, dtype=np.float32)
        self.metrics: dict[str, list[np.ndarray]] = {"max_abs_e_q": [], "rms_e_q": []}
        for j in range(self.n):
            ent = f"reference/q_d/joint_{j + 1}"
            self.rec.log(ent, rr.SeriesLines(names=f"q_d · joint {j + 1}", colors=REFERENCE_COLOR, widths=2.0), static=True)
            self.rec.send_columns(ent, indexes=[self.time], columns=rr.Scalars.columns(scalars=reference[0, :, j]))

    def add(self, trial: History) -> None:
        """Log one finished trial (a one-trial History)."""
        k = trial.first_trial
        color = self.colors[min(k, self.n_trials) - 1]
        series = trial_series(trial)
        for name, values in series.items():
            for j in range(self.n):
                ent = trial_path(name, j + 1, k, self.n_trials)
                self.rec.log(ent, rr.SeriesLines(names=f"trial {k} · joint {j + 1}", colors=color), static=True)
                self.rec.send_columns(ent, indexes=[self.time],
                                      columns=rr.Scalars.columns(scalars=np.ascontiguousarray(values[0, :, j])))
        self.rec.set_time("trial", sequence=k)
        for j in range(self.n):
            self.rec.log(f"at_trial/e_q/joint_{j + 1}",
                         rr.BarChart(series["e_q"][0, :, j], abscissa=self.t, widths=self.bar_width, color=color))
        self.metrics["max_abs_e_q"].append(trial.max_abs("e_q")[0])
        self.metrics["rms_e_q"].append(trial.rms("e_q")[0])
        self.rec.flush()  # to the file now: Rerun's buffer would otherwise grow with the trials

    def close(self) -> Path:
        """Log the per-trial metrics, finish the file and rename it into place."""
        K = len(self.metrics["max_abs_e_q"])
        trials = np.arange(1, K + 1)
        trial = rr.TimeColumn("trial", sequence=trials)
        for name, rows in self.metrics.items():
            values = np.array(rows).reshape(K, self.n)
            for j in range(self.n):
                ent = f"metrics/{name}/joint_{j + 1}"
                self.rec.log(ent, rr.SeriesLines(names=f"joint {j + 1}", colors=JOINT_COLORS[j % len(JOINT_COLORS)]),
                             static=True)
                self.rec.send_columns(ent, indexes=[trial], columns=rr.Scalars.columns(scalars=values[:, j]))
                with np.errstate(divide="ignore"):
                    log10 = np.maximum(np.log10(values[:, j]), -16.0)
                self.rec.log(f"per_trial/log10_{name}/joint_{j + 1}",
                             rr.BarChart(log10, abscissa=trials - 0.5, color=BAR_COLOR), static=True)
        self.rec.flush()
        self.rec.disconnect()
        return self.file.commit()

    def abort(self) -> None:
        """Drop the recording (an error mid-run)."""
        self.rec.disconnect()
        self.file.discard()


def write_recording(out_dir: Path, history: History, keys: dict) -> Path:
    """Write run.rrd of a whole history into ``out_dir`` and return its path (see :class:`RecordingWriter`)."""
    writer = RecordingWriter(out_dir, keys, history.t, history.reference, max(history.n_trials, 1))
    for trial in history.trials():
        writer.add(trial)
    return writer.close()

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
``limits/u_max/joint_<j>/{upper,lower}``
    The drive's torque limits ±u_max (N·m) of a joint that has one, as lines over the trial on
    ``time``, logged once and shown with u (the commanded torque, which the drive clips to them).
``run``
    A static markdown line naming the run: learner, scenario, seed and the run directory (in a
    sweep, the job number and its overrides); every tab shows it above its views, so the
    recording on screen is named whichever of several opened recordings is active.
``per_trial/digits_{max_abs,rms}_e_q/joint_<j>/<k>``
    Static bar charts of the "digits of accuracy" −log10(max_t|e_q| / 1 rad) and
    −log10(RMS e_q / 1 rad) of trial k: one bar at x = k in trial k's colour, so a taller bar is
    a smaller error (a bar below 0 an error above 1 rad) and the bars are the colour key of the
    curves above them. Static data shows whatever timeline is active, so the metrics are visible
    the moment the recording opens on ``time`` (Rerun 0.41 has one active timeline for all views
    and no per-view timeline; a scalar series on ``trial`` would be empty there).
``metrics/{max_abs_e_q,rms_e_q,max_abs_u,sat_frac}/joint_<j>``
    The same metrics, the peak commanded |u| (N·m) and the fraction of samples with |u| > u_max,
    as scalar series on the ``trial`` sequence timeline.
``at_trial/e_q/joint_<j>``
    e_q(t) of trial k as a bar chart at ``trial = k``: on the ``trial`` timeline this view
    follows the cursor, so a reviewer steps through the trials one at a time.

The default blueprint opens on the ``time`` timeline in the tab "errors": one column per joint,
e_qj of every trial above the per-trial bar charts of that joint, under the line naming the run.
Further tabs: "inputs" (v and u), "tracking" (q of every trial against q_d), "rates" (e_dq,
e_ddq), and "step", whose views are on the ``trial`` timeline (switch the time panel to
``trial`` and step with the arrow keys).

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
from flexilc.io.atomic import PipedFile
from flexilc.run.history import SIGNALS, History

RRD_FILE = "run.rrd"
#: Bytes of run.rrd per sample of a joint of a trial, rounded up from the default run's 184 B (33.2 MB for 30
#: trials of 3001 samples × 2 joints): :meth:`RecordingWriter.disk_bytes`'s estimate.
RRD_BYTES_PER_SAMPLE = 200
TRIAL_SERIES = ("q", "dq", "e_q", "e_dq", "e_ddq", "v", "u")
APPLICATION_ID = "flexilc"
REFERENCE_COLOR = [230, 60, 60]
JOINT_COLORS = ([31, 119, 180], [255, 127, 14], [44, 160, 44], [214, 39, 40])  # matplotlib C0..C3
LEGEND_MAX_TRIALS = 10
#: The trials' colour map, looked up once: ``colormaps[name]`` copies the map and its table on every lookup (0.2 ms).
TRIAL_COLORMAP = colormaps["viridis"]
TABS = ("errors", "inputs", "tracking", "rates", "step")
RUN_LABEL = "run"  # entity of the markdown line naming the run
RUN_LABEL_SHARE = 16  # height of each row of a tab against the line naming the run (1)
DIGITS_BAR_WIDTH = 0.8  # width of a per-trial bar, trials
DIGITS_METRICS = ("max_abs_e_q", "rms_e_q")  # per-trial metrics also shown as digits-of-accuracy bars
TORQUE_METRICS = ("max_abs_u", "sat_frac")  # per-trial metrics of the commanded torque, on the trial timeline only


def trial_label(trial: int, n_trials: int) -> str:
    """Zero-padded trial number, as used in entity paths (at least 3 digits)."""
    return f"{trial:0{max(3, len(str(n_trials)))}d}"


def trial_path(series: str, joint: int, trial: int, n_trials: int) -> str:
    """Entity path of one series of one joint (1-based) in one trial (1-based)."""
    return f"trials/{series}/joint_{joint}/{trial_label(trial, n_trials)}"


def run_name(keys: dict, out_dir: Path) -> str:
    """``learner · scenario · seed s · <run directory>``: the recording's name and the line naming
    the run on screen (a sweep job's directory is its number and overrides, ``2_learner=gradient``)."""
    return f"{keys['learner']} · {keys['scenario']} · seed {keys['seed']} · {Path(out_dir).name}"


def trial_color(k: int, n_trials: int) -> np.ndarray:
    """The RGB colour of trial ``k`` of ``n_trials``, shape (3,), uint8: viridis from trial 1 to trial K, at
    (k − 1)/(K − 1) as ``np.linspace(0, 1, K)[k − 1]`` has it; one at a time, so that a run planned for 10⁹
    trials holds no table of 10⁹ colours."""
    if n_trials == 1:
        s = 0.0
    else:  # linspace: i times the step, its last point exactly 1
        s = 1.0 if k == n_trials else (k - 1) * (1.0 / (n_trials - 1))
    return (np.asarray(TRIAL_COLORMAP(s)[:3]) * 255).round().astype(np.uint8)


def accuracy_digits(error: np.ndarray) -> np.ndarray:
    """Digits of accuracy −log10(error / 1 rad), capped at 16 for an error of 0 (same shape)."""
    with np.errstate(divide="ignore"):
        return np.minimum(-np.log10(np.asarray(error, dtype=float)), 16.0)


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


def blueprint(n_joints: int, n_trials: int, tab: str = TABS[0], sources: bool = False) -> rrb.Blueprint:
    """The default blueprint; every entity filter is a trailing ``/**`` or an exact path.

    Parameters
    ----------
    n_joints, n_trials : int
        Shape of the run. Legends (one entry per trial) are shown up to
        ``LEGEND_MAX_TRIALS`` trials; beyond, the per-trial bars of the errors tab (one bar per
        trial in its colour) are the colour key, and the hover tooltip names each curve's trial.
    tab : str
        The tab that opens, one of ``TABS``; the step tab opens on the ``trial`` timeline,
        the others on ``time``.
    sources : bool
        Open the left panel on the list of recordings (several opened together); else it is collapsed.
    """
    check_tab(tab)
    joints = range(1, n_joints + 1)
    legend = n_trials <= LEGEND_MAX_TRIALS
    no_legend = rrb.PlotLegend(visible=False)

    def per_joint(title: str, signal: str, unit: str) -> list[rrb.TimeSeriesView]:
        return [_series_view(f"{title}{j} of every trial ({unit})", f"/trials/{signal}/joint_{j}", legend)
                for j in joints]

    def named(name: str, *rows: rrb.Container) -> rrb.Vertical:
        """A tab: the line naming the run above ``rows``."""
        return rrb.Vertical(rrb.TextDocumentView(origin=f"/{RUN_LABEL}", titlebar=False), *rows,
                            row_shares=[1, *[RUN_LABEL_SHARE] * len(rows)], name=name)

    e_q_views = per_joint("e_q", "e_q", "rad")
    errors = named(TABS[0], rrb.Horizontal(
        *[rrb.Vertical(
            e_q_views[j - 1],
            rrb.Horizontal(*[rrb.BarChartView(name=f"−log10 {label}: taller = smaller error",
                                              origin=f"/per_trial/digits_{metric}/joint_{j}", plot_legend=no_legend)
                             for metric, label in (("max_abs_e_q", f"max|e_q{j}|"), ("rms_e_q", f"RMS e_q{j}"))]),
            row_shares=[3, 2]) for j in joints]))
    inputs = named(TABS[1], rrb.Horizontal(*per_joint("v", "v", "N·m")), rrb.Horizontal(
        *[_series_view(f"u{j} of every trial, commanded, and ±u_max{j} (red) (N·m)", f"/trials/u/joint_{j}", legend,
                       [f"/limits/u_max/joint_{j}/{side}" for side in ("upper", "lower")]) for j in joints]))
    tracking = named(TABS[2], rrb.Horizontal(
        *[_series_view(f"q{j} of every trial and q_d{j} (red) (rad)", f"/trials/q/joint_{j}", legend,
                       [f"/reference/q_d/joint_{j}"]) for j in joints]))
    rates = named(TABS[3], rrb.Horizontal(*per_joint("e_dq", "e_dq", "rad/s")),
                  rrb.Horizontal(*per_joint("e_ddq", "e_ddq", "rad/s²")))
    step = named(
        TABS[4],
        rrb.Horizontal(*[rrb.BarChartView(name=f"e_q{j} of the trial at the cursor (rad)",
                                          origin=f"/at_trial/e_q/joint_{j}", plot_legend=no_legend) for j in joints]),
        rrb.Horizontal(rrb.TimeSeriesView(name="max|e_q| per trial (rad)", origin="/metrics/max_abs_e_q"),
                       rrb.TimeSeriesView(name="RMS e_q per trial (rad)", origin="/metrics/rms_e_q"),
                       rrb.TimeSeriesView(name="peak commanded |u| per trial (N·m)", origin="/metrics/max_abs_u"),
                       rrb.TimeSeriesView(name="saturated fraction |u| > u_max per trial", origin="/metrics/sat_frac")),
    )
    return rrb.Blueprint(
        rrb.Tabs(errors, inputs, tracking, rates, step, active_tab=TABS.index(tab)),
        rrb.BlueprintPanel(state="expanded" if sources else "collapsed"),
        rrb.SelectionPanel(state="collapsed"),
        rrb.TimePanel(timeline="trial" if tab == TABS[4] else "time", state="collapsed", play_state="paused"),
    )


def save_to(rec: rr.RecordingStream, file: PipedFile, **options) -> None:
    """``rec.save(**options)`` into ``file``: Rerun writes into its pipe, so a failed write is
    flexilc's to name (:class:`~flexilc.io.atomic.PipedFile`)."""
    try:
        rec.save(file.source, **options)
    except BaseException:
        file.discard()
        raise
    file.opened()


def finish(rec: rr.RecordingStream, file: PipedFile) -> Path:
    """Flush and close ``rec`` (Rerun writes the footer then) and rename ``file`` into place.

    Raises :class:`~flexilc.errors.OutputError` for a failed write, after dropping the file.
    """
    rec.flush()
    rec.disconnect()
    try:
        return file.commit()
    except BaseException:
        file.discard()
        raise


#: Recordings of at most this many trials get an RRD footer (see :class:`RecordingWriter`).
FOOTER_MAX_TRIALS = 100


class RecordingWriter:
    """run.rrd of a run, written one trial at a time (Rerun streams to the file as it is logged); an
    output sink (:class:`flexilc.experiment.sinks.Sink`).

    Parameters
    ----------
    out_dir : Path
        Run directory; the file is ``.run.rrd.partial`` until :meth:`close` renames it.
    keys : dict
        Run keys ``learner``, ``scenario``, ``seed``; they and the directory name make the
        recording's name shown in the viewer.
    empty : History
        The run's grid ``t`` (N,), s, ``reference`` (3, N, n), q_d, dq_d, ddq_d (q_d is logged
        once), and torque limits ``limits`` (n,), N·m (logged once where finite): a History with no trial.
    planned : int
        Trials planned (trial paths are padded and coloured for this many). Up to
        :data:`FOOTER_MAX_TRIALS` the file gets Rerun's footer (a chunk index for fast random
        access, which ``rerun rrd verify`` checks); beyond, none: the footer's index is held in memory
        until the end and would grow by about 0.2 MB per trial (``rerun rrd optimize`` adds one later).

    A failed write (a full disk, a file-size limit) raises :class:`~flexilc.errors.OutputError`
    naming run.rrd and the reason, at the next trial or at :meth:`close` (see :func:`save_to`).
    """

    def __init__(self, out_dir: Path, keys: dict, empty: History, planned: int):
        out_dir = Path(out_dir)
        t, reference = empty.t, empty.reference
        self.file = PipedFile(out_dir / RRD_FILE)
        self.t, self.n, self.n_trials = t, reference.shape[2], planned
        self.rec = rr.RecordingStream(application_id=APPLICATION_ID, recording_id=uuid.uuid4())
        self.footer = planned <= FOOTER_MAX_TRIALS
        save_to(self.rec, self.file, default_blueprint=blueprint(self.n, planned), write_footer=self.footer)
        name = run_name(keys, out_dir)
        self.rec.send_recording_name(name)
        self.rec.log(RUN_LABEL, rr.TextDocument(f"**{name}**", media_type=rr.MediaType.MARKDOWN), static=True)
        self.time = rr.TimeColumn("time", duration=t)
        self.bar_width = np.full(t.shape, t[1] - t[0] if t.size > 1 else 1.0, dtype=np.float32)
        self.metrics: dict[str, list[np.ndarray]] = {name: [] for name in (*DIGITS_METRICS, *TORQUE_METRICS)}
        ends = rr.TimeColumn("time", duration=t[[0, -1]])
        for j in range(self.n):
            ent = f"reference/q_d/joint_{j + 1}"
            self.rec.log(ent, rr.SeriesLines(names=f"q_d · joint {j + 1}", colors=REFERENCE_COLOR, widths=2.0), static=True)
            self.rec.send_columns(ent, indexes=[self.time], columns=rr.Scalars.columns(scalars=reference[0, :, j]))
            limit = empty.limits[j]
            for side, sign in (("upper", 1.0), ("lower", -1.0)) if np.isfinite(limit) else ():
                ent = f"limits/u_max/joint_{j + 1}/{side}"
                self.rec.log(ent, rr.SeriesLines(names=f"{'+' if sign > 0 else '−'}u_max · joint {j + 1}",
                                                 colors=REFERENCE_COLOR, widths=2.0), static=True)
                self.rec.send_columns(ent, indexes=[ends], columns=rr.Scalars.columns(scalars=np.full(2, sign * limit)))

    @staticmethod
    def disk_bytes(trials: int, samples: int, joints: int) -> dict[str, float]:
        """About what run.rrd of ``trials`` trials of ``samples`` samples × ``joints`` joints takes on disk
        (:data:`RRD_BYTES_PER_SAMPLE`)."""
        return {RRD_FILE: float(trials) * samples * joints * RRD_BYTES_PER_SAMPLE}

    def add(self, trial: History) -> None:
        """Log one finished trial (a one-trial History)."""
        k = trial.first_trial
        color = trial_color(min(k, self.n_trials), self.n_trials)
        series = trial_series(trial)
        lines = [rr.SeriesLines(names=f"trial {k} · joint {j + 1}", colors=color) for j in range(self.n)]  # every signal's
        for name, values in series.items():
            for j in range(self.n):
                ent = trial_path(name, j + 1, k, self.n_trials)
                self.rec.log(ent, lines[j], static=True)
                self.rec.send_columns(ent, indexes=[self.time],
                                      columns=rr.Scalars.columns(scalars=np.ascontiguousarray(values[0, :, j])))
        self.rec.set_time("trial", sequence=k)
        for j in range(self.n):
            self.rec.log(f"at_trial/e_q/joint_{j + 1}",
                         rr.BarChart(series["e_q"][0, :, j], abscissa=self.t, widths=self.bar_width, color=color))
        self.metrics["max_abs_e_q"].append(trial.max_abs("e_q")[0])
        self.metrics["rms_e_q"].append(trial.rms("e_q")[0])
        self.metrics["max_abs_u"].append(trial.max_abs_u[0])
        self.metrics["sat_frac"].append(trial.sat_frac[0])
        # To the file now (Rerun's buffer would otherwise grow with the trials), on Rerun's threads while the next
        # trial runs: waiting for it took a sixth of a trial's logging. A failed write shows at the next check.
        self.rec.flush(timeout_sec=0.0)
        self.file.check()

    def close(self) -> tuple[list[str], dict]:
        """Log the per-trial metrics, finish the file and rename it into place; returns its name and the
        run.json field ``rrd_footer`` (whether it has Rerun's footer)."""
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
                digits = zip(trials, accuracy_digits(values[:, j]), strict=True) if name in DIGITS_METRICS else ()
                for k, value in digits:
                    self.rec.log(f"per_trial/digits_{name}/joint_{j + 1}/{trial_label(k, self.n_trials)}",
                                 rr.BarChart([value], abscissa=[k], widths=[DIGITS_BAR_WIDTH],
                                             color=trial_color(min(k, self.n_trials), self.n_trials)), static=True)
        return [finish(self.rec, self.file).name], {"rrd_footer": self.footer}

    def abort(self) -> None:
        """Drop the recording (an error mid-run)."""
        self.rec.disconnect()
        self.file.discard()


def write_recording(out_dir: Path, history: History, keys: dict) -> Path:
    """Write run.rrd of a whole history into ``out_dir`` and return its path (see :class:`RecordingWriter`)."""
    writer = RecordingWriter(out_dir, keys, history, max(history.n_trials, 1))
    for trial in history.trials():
        writer.add(trial)
    return Path(out_dir) / writer.close()[0][0]

"""run.rrd: every trial on a Rerun timeline.

Layout
------
``trials/<k>/{q, dq, qd, e_q, e_dq, e_ddq, v, u}``
    One entity path per trial k (3 digits, 1-based), two series (one per joint) on the
    within-trial ``time`` timeline (s). ``qd`` is the desired link angle q_d.
``metrics/{max_abs_e_q, rms_e_q}``
    Per-trial metrics, one series per joint, on the ``trial`` sequence timeline.

An explicit :class:`rerun.RecordingStream` is used (no global Rerun state), so writing
works inside launcher worker processes.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from flexilc.history import SIGNALS, History

RRD_FILE = "run.rrd"
TRIAL_SERIES = ("q", "dq", "qd", "e_q", "e_dq", "e_ddq", "v", "u")


def trial_path(trial: int, series: str) -> str:
    """Entity path of one series of one trial (1-based)."""
    return f"trials/{trial:03d}/{series}"


def trial_series(history: History, reference_q: np.ndarray) -> dict[str, np.ndarray]:
    """The logged series, each of shape (K, N, n)."""
    n = history.n_joints
    out = {"q": history.x[:, :, :n], "dq": history.x[:, :, n:2 * n],
           "qd": np.broadcast_to(reference_q, history.v.shape), "v": history.v, "u": history.u}
    for i, name in enumerate(SIGNALS):
        out[name] = history.errors[:, i]
    return out


def blueprint() -> rrb.Blueprint:
    """Opens on the link-angle errors of every trial and the per-trial metrics."""
    return rrb.Blueprint(
        rrb.Vertical(
            rrb.TimeSeriesView(name="e_q of every trial (rad)", origin="/trials", contents="$origin/*/e_q"),
            rrb.Horizontal(
                rrb.TimeSeriesView(name="max |e_q| per trial (rad)", origin="/metrics/max_abs_e_q"),
                rrb.TimeSeriesView(name="RMS e_q per trial (rad)", origin="/metrics/rms_e_q"),
            ),
            row_shares=[2, 1],
        ),
        collapse_panels=True,
    )


def write_recording(out_dir: Path, history: History, keys: dict) -> Path:
    """Write run.rrd into ``out_dir`` and return its path."""
    path = Path(out_dir) / RRD_FILE
    rec = rr.RecordingStream(application_id="flexilc",
                             recording_id=f"{keys['learner']}-{keys['scenario']}-{keys['seed']}")
    rec.save(path, default_blueprint=blueprint())
    n = history.n_joints
    joint_names = [f"joint {i + 1}" for i in range(n)]
    series = trial_series(history, history.reference[0])
    time = rr.TimeColumn("time", duration=history.t)
    for k in range(history.n_trials):
        for name, values in series.items():
            rec.log(trial_path(k + 1, name), rr.SeriesLines(names=joint_names), static=True)
            rec.send_columns(trial_path(k + 1, name), indexes=[time],
                             columns=rr.Scalars.columns(scalars=np.ascontiguousarray(values[k])))
    trial = rr.TimeColumn("trial", sequence=np.arange(1, history.n_trials + 1))
    for name, values in (("max_abs_e_q", history.max_abs("e_q")), ("rms_e_q", history.rms("e_q"))):
        rec.log(f"metrics/{name}", rr.SeriesLines(names=joint_names), static=True)
        rec.send_columns(f"metrics/{name}", indexes=[trial], columns=rr.Scalars.columns(scalars=values))
    rec.flush()
    rec.disconnect()
    return path

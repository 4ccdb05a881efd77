"""Measured trials of a real arm: read, check and complete one log for ``flexilc learn-step``.

A log is Parquet or CSV (by suffix) in the long layout of ``errors.parquet``: one row per
(sample, joint) with columns

- ``t``: time since the start of the trial, s (the same times for every joint);
- ``joint``: 1 … n;
- ``q``: link angle, rad; ``v``: the learning input that was applied, N·m;
- optional ``dq`` (rad/s), ``ddq`` (rad/s²), ``u`` (motor torque, N·m).

The columns and their types are those of :data:`flexilc.io.schema.MEASURED` (checked there, on
the footer of a Parquet log; a CSV log's values are checked cell by cell). Every problem is a
:class:`~flexilc.errors.ConfigError` whose one line names the file, the column and the row
(0-based, as in pandas). Missing ``dq``/``ddq`` are derived from ``q`` by a
zero-phase Butterworth low-pass (``measured.derive``) and central differences (:func:`derive_rates`).

Putting the samples on the grid (:func:`on_grid`: gaps, jitter, rate, horizon) and completing them
(:func:`complete`) are shared with ROS 2 bags (:mod:`flexilc.io.rosbag`); :func:`read_log` reads either.
"""

from __future__ import annotations

import re
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from flexilc.angles import check_radians
from flexilc.errors import ConfigError
from flexilc.io.schema import MEASURED, DamagedFileError, FileKind, check_columns, read_table, unit_of
from flexilc.learners.q_filter import ZeroPhaseLowPass
from flexilc.sim.grid import TimeGrid


@dataclass(frozen=True)
class MeasuredTrial:
    """One measured trial on the config's grid; arrays of shape (N, n) in SI units.

    ``derived`` names the signals computed from q rather than measured; ``v_times`` (s, shape (M,)) and
    ``v_logged`` (N·m, shape (M, n)) are v as the log holds it, before :func:`on_grid`.
    """

    q: np.ndarray
    dq: np.ndarray
    ddq: np.ndarray
    v: np.ndarray
    u: np.ndarray
    derived: tuple = ()
    v_times: np.ndarray | None = None
    v_logged: np.ndarray | None = None


def derive_rates(q: np.ndarray, dt: float, cutoff_hz: float, order: int) -> tuple[np.ndarray, np.ndarray]:
    """dq (rad/s) and ddq (rad/s²) from q (rad, shape (N, n)): zero-phase low-pass, then central differences.

    The low-pass is :class:`~flexilc.learners.q_filter.ZeroPhaseLowPass` (no phase lag, so the
    derived rates are not delayed); ``np.gradient`` takes second-order central differences inside
    and one-sided ones at the ends.
    """
    smooth = ZeroPhaseLowPass(cutoff_hz, order, dt, key="measured.derive")(q)
    dq = np.gradient(smooth, dt, axis=0)
    return dq, np.gradient(dq, dt, axis=0)


def read_long_table(path: Path, kind: FileKind = MEASURED) -> pd.DataFrame:
    """The Parquet or CSV file at ``path`` (by suffix), its columns checked against ``kind``; one ConfigError
    line for a missing, empty, unreadable or unknown file."""
    if not path.is_file():
        raise ConfigError(f"{path}: no such file")
    suffix = path.suffix.lower()
    try:
        if suffix == ".parquet":
            return read_table(path, kind).to_pandas()
        if suffix == ".csv":
            frame = pd.read_csv(path)
            check_columns(path, kind, frame.columns)
            return frame
    except DamagedFileError:
        raise
    except pd.errors.EmptyDataError:
        raise ConfigError(f"{path}: the file is empty") from None
    except (OSError, ValueError, pd.errors.ParserError) as exc:
        raise ConfigError(f"{path}: not a readable {suffix[1:]} file ({' '.join(str(exc).split())[:120]})") from None
    raise ConfigError(f"{path}: unknown format {suffix or '(no suffix)'}; use .parquet or .csv")


def numeric_columns(path: Path, df: pd.DataFrame, kind: FileKind = MEASURED) -> pd.DataFrame:
    """The columns of ``kind`` in ``df`` as numbers, after checking unit suffixes and every value."""
    units = {f.name: unit_of(f) for f in (*kind.schema, *kind.optional) if unit_of(f)}
    unit_suffix = re.compile(rf"^({'|'.join(units)})\s*[_\[( ]\s*([^\])]*)[\])]?$")
    for col in df.columns:
        m = unit_suffix.match(str(col))
        if m and str(col) not in units:
            raise ConfigError(f"{path}: column {col!r} carries a unit of its own; flexilc reads column "
                              f"{m.group(1)!r} in {units[m.group(1)]} (SI units, no suffix)")
    if df.empty:
        raise ConfigError(f"{path}: the file has the columns but no rows")
    numeric = {}
    for col in [c for c in (*kind.schema.names, *kind.optional.names) if c in df.columns]:
        numeric[col] = pd.to_numeric(df[col], errors="coerce").to_numpy(dtype=float)
        bad = np.flatnonzero(~np.isfinite(numeric[col]))
        if bad.size:
            raw = df[col].iloc[bad[0]]
            shown = "NaN or empty" if pd.isna(raw) else repr(str(raw))
            raise ConfigError(f"{path}: column {col!r}, row {bad[0]}: {shown}, not a finite number")
    return pd.DataFrame(numeric)


def per_joint_columns(path: Path, df: pd.DataFrame, n_joints: int) -> tuple[np.ndarray, list, dict]:
    """Check the joints and times of a long-layout table ``df`` (numbers, columns ``t``, ``joint``, …) for an
    arm of ``n_joints`` joints: joints 1 … n, each with samples, times increasing from t = 0 s and the same
    for every joint. Returns the times (s, shape (N,)), the rows of each joint and every other column as an
    array of shape (N, n)."""
    joints = np.sort(df["joint"].unique())
    expected = np.arange(1, n_joints + 1)
    extra = np.setdiff1d(joints, expected)
    if extra.size:
        row = int(np.flatnonzero(df["joint"].to_numpy() == extra[0])[0])
        raise ConfigError(f"{path}: column 'joint', row {row}: joint {extra[0]:g} does not exist on a {n_joints}-joint arm")
    lacking = np.setdiff1d(expected, joints)
    if lacking.size:
        raise ConfigError(f"{path}: column 'joint': joint {lacking[0]} has no samples (the arm has {n_joints} joints)")
    per_joint = [df[df["joint"] == j] for j in expected]
    for part in per_joint:
        tj = part["t"].to_numpy(dtype=float)
        back = np.flatnonzero(np.diff(tj) <= 0)
        if back.size:
            row = int(part.index[back[0] + 1])
            raise ConfigError(f"{path}: column 't', row {row}: time does not increase ({tj[back[0]]:g} s then "
                              f"{tj[back[0] + 1]:g} s)")
    t0 = per_joint[0]["t"].to_numpy(dtype=float)
    for j, part in zip(expected[1:], per_joint[1:], strict=True):
        tj = part["t"].to_numpy(dtype=float)
        m = min(tj.size, t0.size)
        if tj.size != t0.size or np.any(tj[:m] != t0[:m]):
            diff = np.flatnonzero(tj[:m] != t0[:m])
            row = int(part.index[diff[0] if diff.size else m - 1])
            raise ConfigError(f"{path}: column 't', row {row}: joint {j} is not sampled at the times of joint 1")
    if abs(t0[0]) > 1e-9:
        raise ConfigError(f"{path}: column 't', row {int(per_joint[0].index[0])}: a trial starts at t = 0 s, got {t0[0]:g} s")
    columns = {c: np.stack([part[c].to_numpy(dtype=float) for part in per_joint], axis=1)
               for c in df.columns if c not in ("t", "joint")}
    return t0, per_joint, columns


@dataclass(frozen=True)
class Stamps:
    """The sample times of one source (a table's column ``t``, a bag topic's header stamps) and how an error
    names them: ``label`` the source (``"<file>: column 't'"``), ``at(i)`` sample i (``"row 2001"``)."""

    t: np.ndarray
    label: str
    at: Callable[[int], str]


def on_grid(stamps: Stamps, columns: dict, grid: TimeGrid, resample: bool, jitter: float,
            held: tuple = ("v",)) -> dict:
    """``columns`` (each of shape (M, n), sampled at ``stamps.t``, s from 0) on the grid (shape (N, n)).

    A log is constant-rate: every step between stamps lies within 2·``jitter``·dt of the median step
    (``jitter``: a fraction of ``grid.dt``, below 1/2), else a ConfigError names the gap. A log at the
    grid's rate (every stamp within ``jitter``·dt of its grid time i·dt) must hold N samples; exact stamps
    are taken as they are, jittered ones interpolated linearly onto the grid (the error of a signal s is at
    most ½·max|s''|·jitter·dt·(1 + jitter)·dt), except the ``held`` columns: an input applied sample by
    sample (zero-order hold) is the log's sample i at grid time i. A log at another rate is interpolated
    (all columns) only if ``resample``, and must reach the horizon.
    """
    t, dt, N = stamps.t, grid.dt, grid.n_samples
    slack = jitter * dt
    steps = np.diff(t)
    period = float(np.median(steps)) if steps.size else float("nan")
    uneven = np.flatnonzero(np.abs(steps - period) > max(2 * slack, 1e-6 * period)) if steps.size else steps
    if uneven.size:
        i = int(uneven[0])
        raise ConfigError(f"{stamps.label}, {stamps.at(i + 1)}: a gap or uneven step ({steps[i]:g} s against {period:g} s "
                          f"elsewhere, measured.jitter = {jitter:g}·sim.dt); flexilc needs a constant-rate log")
    off = np.abs(t - np.arange(t.size) * dt)
    if t.size > 1 and np.all(off <= slack + 1e-6 * dt):
        if t.size != N:
            raise ConfigError(f"{stamps.label}: {t.size} samples per joint (0 … {t[-1]:g} s), the config's horizon "
                              f"needs {N} (0 … {grid.T:g} s at {dt:g} s)")
        if off.max() <= 1e-9 * dt:
            return dict(columns)
        return {c: a if c in held else _interp(grid.t, t, a) for c, a in columns.items()}
    if not resample:
        raise ConfigError(f"{stamps.label}: sampling period {period:g} s, the config's sim.dt is {dt:g} s "
                          "(set measured.resample=true to interpolate a constant-rate log)")
    if t[-1] < grid.T - 1e-9:
        raise ConfigError(f"{stamps.label}: the log ends at {t[-1]:g} s, before the horizon sim.T = {grid.T:g} s")
    return {c: _interp(grid.t, t, a) for c, a in columns.items()}


def _interp(t_new: np.ndarray, t: np.ndarray, a: np.ndarray) -> np.ndarray:
    """Each column of ``a`` (shape (M, n), at times ``t``) linearly interpolated at ``t_new``."""
    return np.stack([np.interp(t_new, t, a[:, j]) for j in range(a.shape[1])], axis=1)


def check_jitter(jitter: float) -> float:
    """``measured.jitter`` if it is in [0, 1/2) (beyond, a stamp could be nearer another grid time)."""
    if not 0.0 <= jitter < 0.5:
        raise ConfigError(f"measured.jitter = {jitter!r}: a fraction of sim.dt in [0, 0.5)")
    return float(jitter)


def complete(source: str, columns: dict, grid: TimeGrid, q_bound: float, derive: dict, v_times: np.ndarray,
             v_logged: np.ndarray) -> MeasuredTrial:
    """The trial of ``columns`` (on the grid; ``q`` and ``v`` required): |q| checked against ``q_bound``
    (rad; a unit error beyond, ConfigError naming ``source``), missing dq and ddq derived from q."""
    q = columns["q"]
    check_radians(q, q_bound, source)
    derived = tuple(c for c in ("dq", "ddq") if c not in columns)
    if derived:
        dq, ddq = derive_rates(q, grid.dt, derive["cutoff_hz"], derive["order"])
        columns = {"dq": dq, "ddq": ddq, **columns}
    nan = np.full_like(q, np.nan)
    return MeasuredTrial(q=q, dq=columns["dq"], ddq=columns["ddq"], v=columns["v"], u=columns.get("u", nan),
                         derived=derived, v_times=v_times, v_logged=v_logged)


def read_measured(path: str | Path, grid: TimeGrid, n_joints: int, q_bound: float, derive: dict,
                  resample: bool = False, jitter: float = 0.0) -> MeasuredTrial:
    """Read and check one measured trial for the config's grid and arm.

    Parameters
    ----------
    path : str or Path
        The log (.parquet or .csv), layout in the module docstring.
    grid : TimeGrid
        Sampling period and horizon the learner works on.
    n_joints : int
        Joints of the arm.
    q_bound : float
        |q| beyond this (rad) is taken as a unit error (degrees?) and refused.
    derive : dict
        ``cutoff_hz`` and ``order`` of the differentiator for missing dq/ddq.
    resample : bool
        Interpolate a constant-rate log at another period onto the grid (never a log with gaps).
        Missing dq and ddq are always derived from q (a learner with a zero weight on them still
        gets finite numbers); ``MeasuredTrial.derived`` says which.
    jitter : float
        Time stamps may lie this fraction of ``grid.dt`` off a constant rate (:func:`on_grid`).
    """
    path = Path(path)
    df = numeric_columns(path, read_long_table(path))
    t0, per_joint, columns = per_joint_columns(path, df, n_joints)
    rows = per_joint[0].index
    stamps = Stamps(t0, f"{path}: column 't'", lambda i: f"row {int(rows[i])}")
    on = on_grid(stamps, columns, grid, resample, check_jitter(jitter))
    return complete(f"{path}: column 'q'", on, grid, q_bound, derive, t0, columns["v"])


def read_log(path: str | Path, grid: TimeGrid, n_joints: int, q_bound: float, measured: dict,
             joints: list[str]) -> MeasuredTrial:
    """One measured trial from a table (:func:`read_measured`) or a ROS 2 bag directory
    (:func:`flexilc.io.rosbag.read_bag`), with the ``measured.*`` config; ``joints`` are the config's joints
    by name, in its order (a bag's messages name theirs). The bag reader (and the rosbags package) is
    imported only for a bag."""
    path = Path(path)
    if path.is_dir():
        from flexilc.io.rosbag import read_bag  # imports rosbags: only for a bag

        return read_bag(path, grid, joints, q_bound, measured)
    return read_measured(path, grid, n_joints, q_bound, measured["derive"], measured["resample"], measured["jitter"])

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
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from flexilc.angles import check_radians
from flexilc.errors import ConfigError
from flexilc.io.schema import MEASURED, DamagedFileError, check_columns, read_table, unit_of
from flexilc.learners.q_filter import ZeroPhaseLowPass
from flexilc.sim.grid import TimeGrid

REQUIRED = tuple(MEASURED.schema.names)
OPTIONAL = tuple(MEASURED.optional.names)
UNITS = {f.name: unit_of(f) for f in (*MEASURED.schema, *MEASURED.optional) if unit_of(f)}
_UNIT_SUFFIX = re.compile(rf"^({'|'.join(UNITS)})\s*[_\[( ]\s*([^\])]*)[\])]?$")


@dataclass(frozen=True)
class MeasuredTrial:
    """One measured trial on the config's grid; arrays of shape (N, n) in SI units.

    ``derived`` names the signals computed from q rather than measured.
    """

    q: np.ndarray
    dq: np.ndarray
    ddq: np.ndarray
    v: np.ndarray
    u: np.ndarray
    derived: tuple = ()


def derive_rates(q: np.ndarray, dt: float, cutoff_hz: float, order: int) -> tuple[np.ndarray, np.ndarray]:
    """dq (rad/s) and ddq (rad/s²) from q (rad, shape (N, n)): zero-phase low-pass, then central differences.

    The low-pass is :class:`~flexilc.learners.q_filter.ZeroPhaseLowPass` (no phase lag, so the
    derived rates are not delayed); ``np.gradient`` takes second-order central differences inside
    and one-sided ones at the ends.
    """
    smooth = ZeroPhaseLowPass(cutoff_hz, order, dt, key="measured.derive")(q)
    dq = np.gradient(smooth, dt, axis=0)
    return dq, np.gradient(dq, dt, axis=0)


def _read_table(path: Path) -> pd.DataFrame:
    if not path.is_file():
        raise ConfigError(f"{path}: no such file")
    suffix = path.suffix.lower()
    try:
        if suffix == ".parquet":
            return read_table(path, MEASURED).to_pandas()
        if suffix == ".csv":
            frame = pd.read_csv(path)
            check_columns(path, MEASURED, frame.columns)
            return frame
    except DamagedFileError:
        raise
    except pd.errors.EmptyDataError:
        raise ConfigError(f"{path}: the file is empty") from None
    except (OSError, ValueError, pd.errors.ParserError) as exc:
        raise ConfigError(f"{path}: not a readable {suffix[1:]} file ({' '.join(str(exc).split())[:120]})") from None
    raise ConfigError(f"{path}: unknown format {suffix or '(no suffix)'}; use .parquet or .csv")


def _numeric_columns(path: Path, df: pd.DataFrame) -> pd.DataFrame:
    """The known columns of ``df`` as numbers, after checking unit suffixes and every value."""
    for col in df.columns:
        m = _UNIT_SUFFIX.match(str(col))
        if m and str(col) not in UNITS:
            raise ConfigError(f"{path}: column {col!r} carries a unit of its own; flexilc reads column "
                              f"{m.group(1)!r} in {UNITS[m.group(1)]} (SI units, no suffix)")
    if df.empty:
        raise ConfigError(f"{path}: the file has the columns but no rows")
    numeric = {}
    for col in [c for c in (*REQUIRED, *OPTIONAL) if c in df.columns]:
        numeric[col] = pd.to_numeric(df[col], errors="coerce").to_numpy(dtype=float)
        bad = np.flatnonzero(~np.isfinite(numeric[col]))
        if bad.size:
            raw = df[col].iloc[bad[0]]
            shown = "NaN or empty" if pd.isna(raw) else repr(str(raw))
            raise ConfigError(f"{path}: column {col!r}, row {bad[0]}: {shown}, not a finite number")
    return pd.DataFrame(numeric)


def read_measured(path: str | Path, grid: TimeGrid, n_joints: int, q_bound: float, derive: dict,
                  resample: bool = False) -> MeasuredTrial:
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
    """
    path = Path(path)
    df = _numeric_columns(path, _read_table(path))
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
    steps = np.diff(t0)
    if abs(t0[0]) > 1e-9:
        raise ConfigError(f"{path}: column 't', row {int(per_joint[0].index[0])}: a trial starts at t = 0 s, got {t0[0]:g} s")
    period = float(np.median(steps)) if steps.size else float("nan")
    uneven = np.flatnonzero(np.abs(steps - period) > 1e-6 * period) if steps.size else np.array([], int)
    if uneven.size:
        row = int(per_joint[0].index[uneven[0] + 1])
        raise ConfigError(f"{path}: column 't', row {row}: a gap or uneven step ({steps[uneven[0]]:g} s against "
                          f"{period:g} s elsewhere); flexilc needs a constant-rate log")
    columns = {c: np.stack([part[c].to_numpy(dtype=float) for part in per_joint], axis=1)
               for c in (*REQUIRED[2:], *OPTIONAL) if c in df.columns}
    if abs(period - grid.dt) > 1e-6 * grid.dt:
        if not resample:
            raise ConfigError(f"{path}: column 't': sampling period {period:g} s, the config's sim.dt is {grid.dt:g} s "
                              "(set measured.resample=true to interpolate a constant-rate log)")
        if t0[-1] < grid.T - 1e-9:
            raise ConfigError(f"{path}: column 't': the log ends at {t0[-1]:g} s, before the horizon sim.T = {grid.T:g} s")
        columns = {c: np.stack([np.interp(grid.t, t0, a[:, j]) for j in range(n_joints)], axis=1)
                   for c, a in columns.items()}
    elif t0.size != grid.n_samples:
        raise ConfigError(f"{path}: column 't': {t0.size} samples per joint (0 … {t0[-1]:g} s), the config's horizon "
                          f"needs {grid.n_samples} (0 … {grid.T:g} s at {grid.dt:g} s)")
    q = columns["q"]
    check_radians(q, q_bound, f"{path}: column 'q'")
    derived = tuple(c for c in ("dq", "ddq") if c not in columns)
    if derived:
        dq, ddq = derive_rates(q, grid.dt, derive["cutoff_hz"], derive["order"])
        columns.setdefault("dq", dq)
        columns.setdefault("ddq", ddq)
    nan = np.full_like(q, np.nan)
    return MeasuredTrial(q=q, dq=columns.get("dq", nan), ddq=columns.get("ddq", nan), v=columns["v"],
                         u=columns.get("u", nan), derived=derived)

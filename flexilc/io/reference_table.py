"""``reference.kind=table``: q_d(t) of every joint from a file, as a quintic spline.

The file is Parquet or CSV (by suffix) in the long layout of ``learn-step``'s measured trials
(:mod:`flexilc.io.measured`, whose reading and checks it shares): one row per (sample, joint) with columns

- ``t``: time, s, from 0, increasing, the same for every joint (any spacing: the spline needs no constant rate);
- ``joint``: 1 … n;
- ``q``: desired link angle, rad;
- optional ``dq`` (rad/s) and ``ddq`` (rad/s²): only their first and last rows are used, as the spline's
  end conditions (so a move given as ending at rest ends at rest exactly); in between, dq_d and ddq_d are
  the spline's own derivatives, consistent with q_d by construction. Give both or neither.

The spline (:func:`flexilc.reference.spline.spline`) is C⁴ (C³ is what an elastic arm needs: u → q has
relative degree 4). The table must reach the trial's horizon ``sim.T``; after its last sample q_d holds.
Every problem is one :class:`~flexilc.errors.ConfigError` line naming the file, the column and the row.
"""

from __future__ import annotations

from pathlib import Path

import pyarrow as pa

from flexilc.errors import ConfigError
from flexilc.io.measured import numeric_columns, per_joint_columns, read_long_table
from flexilc.io.schema import FileKind, column
from flexilc.reference.piecewise import PiecewisePolynomial
from flexilc.reference.spline import DEGREE, spline

REFERENCE_TABLE = FileKind(
    "a reference table",
    pa.schema([column("t", pa.float64(), "s"), column("joint", pa.int64()), column("q", pa.float64(), "rad")]),
    optional=pa.schema([column("dq", pa.float64(), "rad/s"), column("ddq", pa.float64(), "rad/s²")]))


def table(path: str, n: int, T: float) -> PiecewisePolynomial:
    """The reference of the table at ``path`` for an arm of ``n`` joints over the horizon ``T`` (s).

    Raises
    ------
    ConfigError
        ``<file>: column '<c>', row <r>: …`` for a missing column, a value that is not a finite number, a
        joint outside 1 … n or without samples, times that do not increase (repeated or back), a table not
        starting at 0 s or ending before ``T``, fewer than 6 samples, or only one of dq and ddq.
    """
    if path is None:
        raise ConfigError("reference.path is required by reference.kind=table (a .parquet or .csv file)")
    file = Path(path)
    t, _, columns = per_joint_columns(file, numeric_columns(file, read_long_table(file, REFERENCE_TABLE), REFERENCE_TABLE), n)
    if t[-1] < T - 1e-9:
        raise ConfigError(f"{file}: column 't': the table ends at {t[-1]:g} s, before the horizon sim.T = {T:g} s")
    if t.size <= DEGREE:
        raise ConfigError(f"{file}: column 't': {t.size} samples per joint, a quintic spline needs at least {DEGREE + 1}")
    given = [c for c in ("dq", "ddq") if c in columns]
    if len(given) == 1:
        missing = ({"dq", "ddq"} - set(given)).pop()
        raise ConfigError(f"{file}: column {given[0]!r} without column {missing!r}: the spline takes both as its end "
                          "conditions, or neither")
    ends = (columns["dq"][[0, -1]], columns["ddq"][[0, -1]]) if given else None
    return spline(t, columns["q"], ends)

"""Parquet error histories: long by sample, self-describing, zstd-compressed.

``errors.parquet``: one row per (trial, k, joint), columns ``trial`` (1-based), ``k``,
``t`` (s), ``joint`` (1-based), ``e_q`` (rad), ``e_dq`` (rad/s), ``e_ddq`` (rad/s²),
``v`` (N·m, the learning input), ``u`` (N·m, the commanded motor torque, before the drive's
clip at ±u_max; the applied torque is its clip) and the run keys ``learner``, ``scenario``,
``seed`` (dictionary-encoded).

``summary.parquet``: one row per (trial, joint) with ``max_abs_*`` and ``rms_*`` of each
error signal, ``max_abs_u`` (N·m, the peak commanded |u|), ``u_max`` (N·m, the drive's limit,
``inf`` for none) and ``sat_frac`` (the fraction of the trial's samples with |u| > u_max + 1 µN·m,
:data:`flexilc.run.history.SATURATION_TOL`), and
the run keys. Runs saved before ``u`` and the torque columns existed lack them; the readers
accept that (:attr:`flexilc.io.schema.FileKind.added`).

How much of the histories a run keeps is its output level (``output.histories``, :data:`HISTORIES`):
``all`` writes every trial to errors.parquet, ``last`` only the last trial, ``summary`` no
errors.parquet at all (summary.parquet is always written).

The columns, their types and units are declared once in :mod:`flexilc.io.schema`: the tables
are cast to those schemas here, and :func:`read_errors` and :func:`read_summary` check them.
"""

from __future__ import annotations

from collections.abc import Sequence
from contextlib import suppress
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from flexilc.errors import ConfigError
from flexilc.io.atomic import AtomicFile, atomic_path, writing
from flexilc.io.schema import ERRORS, SUMMARY, FileKind, read_table
from flexilc.run.history import SIGNALS, History

if TYPE_CHECKING:  # the readers' frames; pandas (0.7 s to import) is loaded by to_pandas when one is read
    import pandas as pd

ERRORS_FILE = "errors.parquet"
#: Trials per row group of errors.parquet.
ROW_GROUP_TRIALS = 16
#: Bytes of errors.parquet per row (a sample of a joint of a trial), rounded up from the paper's noisy run
#: (49 B: noise leaves zstd little to compress): :meth:`ParquetWriter.disk_bytes`'s estimate.
ERRORS_BYTES_PER_ROW = 64
SUMMARY_FILE = "summary.parquet"
#: Output levels of ``output.histories``: which trials errors.parquet keeps.
HISTORIES = ("all", "last", "summary")


def check_histories(level: str) -> str:
    """``level`` if it is one of :data:`HISTORIES`, else a ConfigError naming it."""
    if level not in HISTORIES:
        raise ConfigError(f"output.histories must be one of {', '.join(HISTORIES)}, got {level!r}")
    return level


def _numeric(values: np.ndarray) -> pa.Array:
    """``pa.array(values)`` of a 1-D numeric NumPy array, sharing its memory. Built from the buffer
    because ``pa.array`` asks pandas whether ``values`` is a pandas object, which imports pandas
    (0.7 s of a run's start) in a process that never reads a frame."""
    values = np.ascontiguousarray(values)
    return pa.Array.from_buffers(pa.from_numpy_dtype(values.dtype), len(values), [None, pa.py_buffer(values)])


def _string(text: str) -> pa.Array:
    """A one-element string array (see :func:`_numeric`)."""
    data = text.encode()
    return pa.Array.from_buffers(pa.string(), 1, [None, pa.py_buffer(np.array([0, len(data)], dtype=np.int32)),
                                                  pa.py_buffer(data)])


def _with_keys(columns: dict, n_rows: int, keys: dict, kind: FileKind) -> pa.Table:
    """The table of ``columns`` and the run ``keys``, cast to the schema ``kind`` declares (its readers check it)."""
    arrays = {name: _numeric(values) for name, values in columns.items()}
    for key in ("learner", "scenario"):
        arrays[key] = pa.DictionaryArray.from_arrays(_numeric(np.zeros(n_rows, dtype=np.int32)), _string(str(keys[key])))
    arrays["seed"] = _numeric(np.full(n_rows, int(keys["seed"]), dtype=np.int64))
    return pa.table(arrays).cast(kind.schema)


def errors_table(history: History, keys: dict) -> pa.Table:
    """The long error table of a history (see module docstring; its columns are
    :meth:`History.long_columns <flexilc.run.history.History.long_columns>`)."""
    columns = history.long_columns()
    return _with_keys(columns, len(columns["trial"]), keys, ERRORS)


def summary_columns(history: History) -> dict[str, np.ndarray]:
    """The summary's numeric columns: per (trial, joint) maxima and RMS of each error signal, the peak
    commanded |u| (N·m), the drive's limit u_max (N·m, ``inf``: none) and the saturated fraction."""
    n = history.n_joints
    trial, joint = np.meshgrid(history.trial_numbers, np.arange(1, n + 1), indexing="ij")
    columns = {"trial": trial.ravel().astype(np.int32), "joint": joint.ravel().astype(np.int8)}
    for i, name in enumerate(SIGNALS):  # the history's own maxima and RMS, computed once per trial
        columns[f"max_abs_{name}"] = history.max_abs_all[:, i].ravel()
        columns[f"rms_{name}"] = history.rms_all[:, i].ravel()
    columns["max_abs_u"] = history.max_abs_u.ravel()
    columns["u_max"] = np.broadcast_to(history.limits, (history.n_trials, n)).ravel()
    columns["sat_frac"] = history.sat_frac.ravel()
    return columns


def summary_table(history: History, keys: dict) -> pa.Table:
    """Per (trial, joint) maxima and RMS of each error signal, with the run keys."""
    return _with_keys(summary_columns(history), history.n_trials * history.n_joints, keys, SUMMARY)


class ParquetWriter:
    """errors.parquet and summary.parquet of a run, written one trial at a time (an output sink,
    :class:`flexilc.experiment.sinks.Sink`).

    ``add`` appends a trial's rows to errors.parquet, in row groups of :data:`ROW_GROUP_TRIALS`
    trials (so memory does not grow with the trials: the file's footer keeps about 1 KB of
    metadata per row group), and keeps its summary rows; ``close`` writes summary.parquet and
    renames both files into place (until then they are ``.<name>.partial``). ``histories``
    (:data:`HISTORIES`) says which trials errors.parquet keeps: ``last`` holds back one trial
    until ``close``, ``summary`` writes no errors.parquet. A failed write raises
    :class:`~flexilc.errors.OutputError` naming the file; ``close`` then drops the partial files.
    """

    def __init__(self, out_dir: Path, keys: dict, empty: History, histories: str = "all"):
        self.out_dir, self.keys, self.empty = Path(out_dir), keys, empty
        self.histories = check_histories(histories)
        self.out_dir.mkdir(parents=True, exist_ok=True)
        self._errors = AtomicFile(self.out_dir / ERRORS_FILE) if histories != "summary" else None
        self._writer = None
        self._pending: list[History] = []
        self._summaries: list[dict] = []  # numeric columns only: small, whatever the number of trials

    def add(self, trial: History) -> None:
        self._summaries.append(summary_columns(trial))
        if self.histories == "last":
            self._pending = [trial]
        elif self.histories == "all":
            self._pending.append(trial)
            if len(self._pending) >= ROW_GROUP_TRIALS:
                self._flush()

    def _flush(self) -> None:
        table = pa.concat_tables([errors_table(trial, self.keys) for trial in self._pending])
        with writing(self._errors.path):
            if self._writer is None:
                self._writer = pq.ParquetWriter(self._errors.tmp, table.schema, compression="zstd")
            self._writer.write_table(table)
        self._pending.clear()

    @staticmethod
    def disk_bytes(trials: int, samples: int, joints: int, histories: str = "all") -> dict[str, float]:
        """About what errors.parquet of ``trials`` trials of ``samples`` samples × ``joints`` joints takes on disk
        (:data:`ERRORS_BYTES_PER_ROW`; the trials ``histories`` keeps); summary.parquet is a few kB."""
        kept = {"all": trials, "last": min(trials, 1), "summary": 0}[check_histories(histories)]
        return {ERRORS_FILE: float(kept) * samples * joints * ERRORS_BYTES_PER_ROW}

    def close(self) -> tuple[list[str], dict]:
        """Write what is held back and summary.parquet, rename the files into place; returns their names
        (and no run.json field)."""
        if not self._summaries:  # no finished trial: empty tables with the full schema
            self.add(self.empty)
        files = [SUMMARY_FILE]
        try:
            if self._errors is not None:
                if self._pending:
                    self._flush()
                with writing(self._errors.path):
                    self._writer.close()  # writes the footer
                self._errors.commit()
                files.insert(0, ERRORS_FILE)
            columns = {c: np.concatenate([rows[c] for rows in self._summaries]) for c in self._summaries[0]}
            with atomic_path(self.out_dir / SUMMARY_FILE) as tmp:
                pq.write_table(_with_keys(columns, len(columns["trial"]), self.keys, SUMMARY), tmp, compression="zstd")
        except BaseException:
            self.abort()
            raise
        return files, {}

    def abort(self) -> None:
        """Drop what was written (an error mid-run, a failed write)."""
        if self._writer is not None:
            with suppress(OSError):  # closing writes a footer, which a full disk refuses again; the file goes anyway
                self._writer.close()
        if self._errors is not None:
            self._errors.discard()


def write_history(out_dir: Path, history: History, keys: dict, histories: str = "all") -> list[str]:
    """Write errors.parquet and summary.parquet of a whole history into ``out_dir``; return the file names."""
    writer = ParquetWriter(out_dir, keys, empty=history, histories=histories)
    for trial in history.trials():
        writer.add(trial)
    return writer.close()[0]


def read_errors(run_dir: Path, columns: Sequence[str] | None = None) -> pd.DataFrame:
    """errors.parquet of ``run_dir`` (only its ``columns``, None: all), checked against
    :data:`~flexilc.io.schema.ERRORS`."""
    return read_table(Path(run_dir) / ERRORS_FILE, ERRORS, columns).to_pandas()


def read_summary(run_dir: Path) -> pd.DataFrame:
    """summary.parquet of ``run_dir``, checked against :data:`~flexilc.io.schema.SUMMARY`."""
    return read_table(Path(run_dir) / SUMMARY_FILE, SUMMARY).to_pandas()


def first_trial_max_abs_e_q(run_dir: Path) -> np.ndarray:
    """max over t of |e_q| in trial 1 per joint, rad, shape (n,), from summary.parquet of ``run_dir`` (checked
    as :func:`read_summary` checks it), read without pandas (0.3–0.7 s to import, which Arrow's ``to_numpy`` and
    ``filter`` do): a single run's closing account needs no more. The table is one row per trial and joint."""
    table = read_table(Path(run_dir) / SUMMARY_FILE, SUMMARY)
    trial, joint, max_abs = (np.array(table.column(name).to_pylist()) for name in ("trial", "joint", "max_abs_e_q"))
    first = trial == 1
    return max_abs[first][np.argsort(joint[first], kind="stable")]

"""Parquet error histories: long by sample, self-describing, zstd-compressed.

``errors.parquet``: one row per (trial, k, joint), columns ``trial`` (1-based), ``k``,
``t`` (s), ``joint`` (1-based), ``e_q`` (rad), ``e_dq`` (rad/s), ``e_ddq`` (rad/s²),
``v`` (N·m, the learning input) and the run keys ``learner``, ``scenario``, ``seed``
(dictionary-encoded).

``summary.parquet``: one row per (trial, joint) with ``max_abs_*`` and ``rms_*`` of each
error signal and the run keys.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from flexilc.history import SIGNALS, History

ERRORS_FILE = "errors.parquet"
SUMMARY_FILE = "summary.parquet"


def _with_keys(columns: dict, n_rows: int, keys: dict) -> pa.Table:
    arrays = {name: pa.array(values) for name, values in columns.items()}
    for key in ("learner", "scenario"):
        arrays[key] = pa.DictionaryArray.from_arrays(pa.array(np.zeros(n_rows, dtype=np.int32)),
                                                     pa.array([str(keys[key])]))
    arrays["seed"] = pa.array(np.full(n_rows, int(keys["seed"]), dtype=np.int64))
    return pa.table(arrays)


def errors_table(history: History, keys: dict) -> pa.Table:
    """The long error table of a history (see module docstring)."""
    K, _, N, n = history.errors.shape
    trial, k, joint = np.meshgrid(np.arange(1, K + 1), np.arange(N), np.arange(1, n + 1), indexing="ij")
    columns = {"trial": trial.ravel().astype(np.int32), "k": k.ravel().astype(np.int32),
               "t": np.broadcast_to(history.t[None, :, None], (K, N, n)).ravel(),
               "joint": joint.ravel().astype(np.int8)}
    for i, name in enumerate(SIGNALS):
        columns[name] = history.errors[:, i].ravel()
    columns["v"] = history.v.ravel()
    return _with_keys(columns, K * N * n, keys)


def summary_table(history: History, keys: dict) -> pa.Table:
    """Per (trial, joint) maxima and RMS of each error signal."""
    K, n = history.n_trials, history.n_joints
    trial, joint = np.meshgrid(np.arange(1, K + 1), np.arange(1, n + 1), indexing="ij")
    columns = {"trial": trial.ravel().astype(np.int32), "joint": joint.ravel().astype(np.int8)}
    for name in SIGNALS:
        columns[f"max_abs_{name}"] = history.max_abs(name).ravel()
        columns[f"rms_{name}"] = history.rms(name).ravel()
    return _with_keys(columns, K * n, keys)


def write_history(out_dir: Path, history: History, keys: dict) -> list[str]:
    """Write errors.parquet and summary.parquet into ``out_dir``; return the file names."""
    out_dir = Path(out_dir)
    pq.write_table(errors_table(history, keys), out_dir / ERRORS_FILE, compression="zstd")
    pq.write_table(summary_table(history, keys), out_dir / SUMMARY_FILE, compression="zstd")
    return [ERRORS_FILE, SUMMARY_FILE]


def read_errors(run_dir: Path) -> pd.DataFrame:
    return pd.read_parquet(Path(run_dir) / ERRORS_FILE)


def read_summary(run_dir: Path) -> pd.DataFrame:
    return pd.read_parquet(Path(run_dir) / SUMMARY_FILE)

"""Reference motions in NumPy, written independently of flexilc's, and the tables that sample them."""

from pathlib import Path

import numpy as np
import pandas as pd

#: The paper's start and goal, rad, and the duration of its move, s (the septic reference's defaults).
Q0, Q_FINAL, T_END = (-1.57, 2.967), (0.261, 0.8726), 2.5


def septic_move(t, q0=Q0, q1=Q_FINAL, t_end=T_END):
    """q_d, dq_d, ddq_d and the jerk of q0 + (q1 − q0) s(τ), s = 35τ⁴ − 84τ⁵ + 70τ⁶ − 20τ⁷, τ = t / t_end
    clipped to [0, 1]; each shape (N, n)."""
    tau = np.clip(np.asarray(t, dtype=float) / t_end, 0.0, 1.0)[..., None]
    s = tau**4 * (35 - 84 * tau + 70 * tau**2 - 20 * tau**3)
    ds = tau**3 * (140 - 420 * tau + 420 * tau**2 - 140 * tau**3) / t_end
    dds = tau**2 * (420 - 1680 * tau + 2100 * tau**2 - 840 * tau**3) / t_end**2
    ddds = tau * (840 - 5040 * tau + 8400 * tau**2 - 4200 * tau**3) / t_end**3
    step = np.asarray(q1, dtype=float) - np.asarray(q0, dtype=float)
    return np.asarray(q0, dtype=float) + step * s, step * ds, step * dds, step * ddds


def write_table(path: Path, t, q, **extra) -> Path:
    """A reference table in the long layout (t, joint, q and the columns of ``extra``, each (N, n)); the
    format by the suffix of ``path``."""
    t = np.asarray(t, dtype=float)
    n = q.shape[1]
    frame = pd.DataFrame({"t": np.repeat(t, n), "joint": np.tile(np.arange(1, n + 1), t.size), "q": q.ravel(),
                          **{k: np.asarray(v).ravel() for k, v in extra.items()}})
    if path.suffix == ".csv":
        frame.to_csv(path, index=False)
    else:
        frame.to_parquet(path)
    return path


def septic_table(path: Path, dt: float, T: float = 3.0) -> Path:
    """The septic move sampled every ``dt`` s over [0, T], q only."""
    t = np.round(np.arange(0.0, T + dt / 2, dt), 12)
    return write_table(path, t, septic_move(t)[0])

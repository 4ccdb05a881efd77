"""Measured trials made with flexilc's simulator as the arm, written in learn-step's layout (t, joint, q, v, …)."""

import dataclasses

import numpy as np
import pandas as pd


def write_log(path, t, signals: dict) -> None:
    """The long layout of a measured trial: one row per sample and joint, ``t``, ``joint`` and each of
    ``signals`` (name -> array (N, n)); Parquet or CSV by the suffix of ``path``."""
    N, n = next(iter(signals.values())).shape
    frame = pd.DataFrame({"t": np.repeat(t, n), "joint": np.tile(np.arange(1, n + 1), N),
                          **{name: np.asarray(a).ravel() for name, a in signals.items()}})
    frame.to_parquet(path) if str(path).endswith(".parquet") else frame.to_csv(path, index=False, float_format="%.17g")


def issued_input(path, n: int) -> np.ndarray:
    """The input learn-step wrote to ``path`` (Parquet or CSV by the suffix, rows ``k``, ``joint``, ``v``), shape
    (N, n), N·m, as a writable array: pandas hands out a read-only one, for which numba would compile the
    trial kernel again (a second signature, about 14 s on a cold cache)."""
    frame = pd.read_parquet(path) if str(path).endswith(".parquet") else pd.read_csv(path)
    return frame.sort_values(["k", "joint"]).v.to_numpy(copy=True).reshape(-1, n)


def true_loop(exp, **plant_changes):
    """``exp``'s nominal closed loop (its feedback and feed-forward) around the plant with ``plant_changes``
    (field -> value, e.g. ``K=(700.0, 700.0)``): the "true" arm."""
    return dataclasses.replace(exp.nominal, plant=dataclasses.replace(exp.nominal.plant, **plant_changes))


def simulate_logs(loop, folder, trials: int, sigma_q: float = 0.0, seed: int = 0, delta=(0.0,), v=None,
                  signals=("q", "v")) -> list:
    """``trials`` trials of ``loop`` from q_d(0) + ``delta`` under ``v`` (default 0), q with white noise of
    ``sigma_q`` rad, written as ``folder/trial_<r>.parquet`` with the columns ``signals``; returns the paths."""
    rng = np.random.default_rng(seed)
    n, N = loop.n_joints, loop.grid.n_samples
    v = np.zeros((N, n)) if v is None else v
    res = loop.simulate(loop.initial_state(delta), v)
    assert res.ok
    paths = []
    for r in range(1, trials + 1):
        q = res.x[:, :n] + sigma_q * rng.standard_normal((N, n))
        every = {"q": q, "dq": res.x[:, n:2 * n], "ddq": res.ddq, "u": res.u, "v": v}
        path = folder / f"trial_{r}.parquet"
        write_log(path, loop.grid.t, {s: every[s] for s in signals})
        paths.append(path)
    return paths

"""One learning step from a measured trial: what ``flexilc learn-step`` does, for a real arm.

The arm runs trial k with input v_k and logs it; :func:`learn_step` reads the log, adds it to a
state directory and computes v_{k+1} with the configured learner, exactly as the driver loop
(:func:`flexilc.run.driver.run_trials`) does between simulated trials. The learner never sees the
simulator; a model-based learner uses its nominal model, linearised along the nominal trial
under the measured trial's input v_k (the arm's rotor states are not measured).

The state directory is a run directory: ``errors.parquet``, ``summary.parquet``, ``run.json``,
``run.rrd``, ``.hydra/config.yaml`` for ``flexilc figures`` and ``flexilc view``, plus
``measured/trial_<k>.npz`` (each measured trial, as read) and ``learner_state.npz`` (the last p
inputs and measured errors the learner needs, most recent first).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
from omegaconf import OmegaConf

from flexilc.errors import ConfigError
from flexilc.experiment.experiment import Experiment
from flexilc.experiment.record import RUN_FILE, read_run_info
from flexilc.io.atomic import atomic_path
from flexilc.io.measured import MeasuredTrial, read_measured
from flexilc.run.driver import measured_errors
from flexilc.run.history import History

STATE_FILE = "learner_state.npz"
MEASURED_DIR = "measured"


def _trial_file(state: Path, k: int) -> Path:
    return state / MEASURED_DIR / f"trial_{k:05d}.npz"


def _check_state(state: Path, exp: Experiment) -> int:
    """The number of trials already in ``state`` (0 for a new one); refuses a state made by another setup."""
    if not (state / RUN_FILE).exists():
        if state.exists() and any(state.iterdir()):
            raise ConfigError(f"--state {state}: not empty and not a learn-step state (no {RUN_FILE})")
        return 0
    info = read_run_info(state)
    grid = exp.nominal.grid
    now = {"learner": exp.keys["learner"], "learner_order": exp.learner.order, "n_joints": exp.nominal.n_joints,
           "samples": grid.n_samples, "dt": grid.dt}
    for key, value in now.items():
        if info.get(key) != value:
            raise ConfigError(f"--state {state} was made with {key} = {info.get(key)!r}, this call has {value!r}; "
                              "use a new state directory for a new setup")
    return int(info["trials_completed"])


def _history(state: Path, exp: Experiment, K: int) -> History:
    """The measured trials 1…K of a state as a History (rotor states unknown: NaN)."""
    loop = exp.nominal
    ref = np.stack(loop.reference.sample(loop.grid.t))
    trials = [np.load(_trial_file(state, k)) for k in range(1, K + 1)]
    nan = np.full_like(trials[0]["q"], np.nan)
    x = np.stack([np.concatenate([d["q"], d["dq"], nan, nan], axis=1) for d in trials])
    errors = np.stack([measured_errors(ref, d["q"], d["dq"], d["ddq"]) for d in trials])
    return History(t=loop.grid.t, x=x, ddq=np.stack([d["ddq"] for d in trials]), u=np.stack([d["u"] for d in trials]),
                   v=np.stack([d["v"] for d in trials]), errors=errors, reference=ref, keys=dict(exp.keys))


def write_input(path: Path, v: np.ndarray, t: np.ndarray) -> None:
    """v (N·m, shape (N, n)) in the long layout: columns k, t, joint, v; Parquet or CSV by suffix."""
    N, n = v.shape
    k, joint = np.meshgrid(np.arange(N), np.arange(1, n + 1), indexing="ij")
    frame = pd.DataFrame({"k": k.ravel().astype(np.int32), "t": np.repeat(t, n), "joint": joint.ravel().astype(np.int8),
                          "v": v.ravel()})
    suffix = path.suffix.lower()
    if suffix not in (".parquet", ".csv"):
        raise ConfigError(f"--out {path}: unknown format {suffix or '(no suffix)'}; use .parquet or .csv")
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(path) as tmp:  # a failed write: OutputError naming the file
        frame.to_parquet(tmp, index=False) if suffix == ".parquet" else frame.to_csv(tmp, index=False, float_format="%.17g")


def _write_record(out: Path, record: dict) -> None:
    """The step's record beside ``out`` (``<out>.json``)."""
    with atomic_path(out.with_suffix(".json")) as tmp:
        tmp.write_text(json.dumps(record, indent=2) + "\n")


def _save_arrays(path: Path, **arrays: np.ndarray) -> None:
    """``np.savez`` of ``arrays`` to ``path``, written whole or not at all."""
    with atomic_path(path) as tmp, open(tmp, "wb") as f:  # a file object: np.savez would append .npz to the name
        np.savez(f, **arrays)


def learn_step(exp: Experiment, state: Path, data: Path | None, out: Path, measured_cfg: dict,
               rerun: bool = True) -> dict:
    """Add the measured trial ``data`` to ``state`` and write the next input to ``out``.

    With no ``data`` on a new state, writes v_1 = 0 (trial 1 runs without learning input).
    Returns the record also written beside ``out`` (``<out>.json``).
    """
    state, out = Path(state), Path(out)
    loop, learner = exp.nominal, exp.learner
    grid, n = loop.grid, loop.n_joints
    K = _check_state(state, exp)
    if data is None:
        if K:
            raise ConfigError(f"--data is required: {state} holds {K} trials, the next step needs the log of trial {K + 1}")
        write_input(out, np.zeros((grid.n_samples, n)), grid.t)
        record = {"next_trial": 1, "measured_trial": None, "learner": exp.keys["learner"], "out": str(out)}
        _write_record(out, record)
        return record
    trial: MeasuredTrial = read_measured(data, grid, n, loop.q_bound, measured_cfg["derive"], measured_cfg["resample"])
    k = K + 1
    ref = loop.reference.sample(grid.t)
    e = measured_errors(ref, trial.q, trial.dq, trial.ddq)
    past_v, past_e = [trial.v], [e]
    if K and (state / STATE_FILE).exists():
        with np.load(state / STATE_FILE) as saved:
            past_v += list(saved["v"])
            past_e += list(saved["e"])
    past_v, past_e = past_v[: learner.order], past_e[: learner.order]
    v_next = learner.next_input(past_v, past_e)
    if not np.all(np.isfinite(v_next)):
        raise ConfigError(f"the learner's next input is not finite after trial {k}; nothing written")

    (state / MEASURED_DIR).mkdir(parents=True, exist_ok=True)
    _save_arrays(_trial_file(state, k), q=trial.q, dq=trial.dq, ddq=trial.ddq, v=trial.v, u=trial.u)
    _save_arrays(state / STATE_FILE, v=np.stack(past_v), e=np.stack(past_e))
    write_input(out, v_next, grid.t)
    history = _history(state, exp, k)
    hydra_dir = state / ".hydra"
    hydra_dir.mkdir(exist_ok=True)
    if exp.config is not None:
        OmegaConf.save(exp.config, hydra_dir / "config.yaml")
    summary = {"max_abs_e_q": history.max_abs("e_q")[-1].tolist(), "rms_e_q": history.rms("e_q")[-1].tolist()}
    exp.save(history, state, rerun=rerun, source="measured", data=str(data), derived=list(trial.derived),
             n_joints=n, samples=grid.n_samples, dt=grid.dt, last_input=str(out))
    record = {"measured_trial": k, "next_trial": k + 1, "learner": exp.keys["learner"], "data": str(data),
              "derived": list(trial.derived), "out": str(out), "state": str(state), "summary": summary}
    _write_record(out, record)
    return record

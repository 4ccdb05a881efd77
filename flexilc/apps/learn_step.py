"""One learning step from a measured trial: what ``flexilc learn-step`` does, for a real arm.

The arm runs trial k with input v_k and logs it; :func:`learn_step` reads the log, adds it to a
state directory and computes v_{k+1} with the configured learner, exactly as the driver loop
(:func:`flexilc.run.driver.run_trials`) does between simulated trials. The learner never sees the
simulator; a model-based learner uses its nominal model, linearised along the nominal trial
under the measured trial's input v_k (the arm's rotor states are not measured).

The state directory is a run directory: ``errors.parquet``, ``summary.parquet``, ``run.json`` and
``.hydra/config.yaml`` for ``flexilc figures``, plus ``session.json`` (the setup it was made with),
``next_input.npz`` (the input it issued last and the trial it is for), ``measured/trial_<k>.npz`` (each
measured trial, as read, added once and never rewritten) and ``learner_state.npz`` (the last p inputs and
measured errors the learner needs, most recent first).

A step does not write the Rerun recording: ``flexilc view STATE`` makes ``run.rrd`` from the measured
trials when the state has changed since (:func:`state_recording`). Written at every step it was 80 % of a
step's file work at trial 50 (0.9 s of 1.1 s, growing with every trial) and its imports (Rerun,
matplotlib) 0.5 s more, while the arm waits; the Parquet files are written whole at every step (Parquet
has no append: 0.2 s for 50 trials of the paper's arm).

Safe on hardware: a log continues a session only if its ``v`` is the input the state issued last
(to ``measured.v_tol`` of its peak), so the same log twice, or the log of another session, is
refused; a log on a state that does not exist is refused unless ``new`` (a misspelt ``--state``
does not start a fresh session silently). ``next_input.npz`` is written last: a step that fails
midway leaves the state asking for the same log again.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
from omegaconf import DictConfig, OmegaConf

from flexilc.errors import ConfigError
from flexilc.experiment.experiment import Experiment
from flexilc.io.atomic import atomic_path
from flexilc.io.measured import MeasuredTrial, read_log
from flexilc.learners.limits import CLIP, OWN, clip_input, limit_rule
from flexilc.run.driver import measured_errors
from flexilc.run.history import History

STATE_FILE = "learner_state.npz"
SESSION_FILE = "session.json"
ISSUED_FILE = "next_input.npz"
MEASURED_DIR = "measured"
CONFIG_FILE, OVERRIDES_FILE = ".hydra/config.yaml", ".hydra/overrides.yaml"  # as Hydra names them in a run


def session_config(state: Path, overrides: list[str]) -> DictConfig:
    """The config of a step: the one ``state`` saved at its last step when this call's ``overrides`` are the
    same (loading it takes 0.03 s, composing 0.3 s), else composed from ``overrides``. So a session keeps the
    config it was composed with: a config file edited during the session takes effect in a new state."""
    saved, config = Path(state) / OVERRIDES_FILE, Path(state) / CONFIG_FILE
    if saved.is_file() and config.is_file() and OmegaConf.to_container(OmegaConf.load(saved)) == list(overrides):
        return OmegaConf.load(config)
    from flexilc.config.compose import compose_config

    return compose_config(list(overrides))


def _trial_file(state: Path, k: int) -> Path:
    return state / MEASURED_DIR / f"trial_{k:05d}.npz"


def _setup(exp: Experiment) -> dict:
    grid = exp.nominal.grid
    return {"learner": exp.keys["learner"], "learner_order": exp.learner.order, "n_joints": exp.nominal.n_joints,
            "samples": grid.n_samples, "dt": grid.dt}


def _open_state(state: Path, exp: Experiment, data: Path | None, new: bool) -> tuple[int, np.ndarray] | None:
    """The trials already in ``state`` and the input it issued last (shape (N, n)); None for a session
    still to be made. Refuses a state made by another setup, a log on a state that does not exist
    unless ``new``, and ``new`` on a state that exists."""
    if not state.exists() or (state.is_dir() and not any(state.iterdir())):
        if data is not None and not new:
            raise ConfigError(f"--state {state} does not exist: a log continues the session of its state; give --new "
                              "to start a session with this log as trial 1 (or correct the path)")
        return None
    if not (state / SESSION_FILE).is_file():
        older = (" (made by an older flexilc, which did not record the input it issued: start a new state)"
                 if (state / MEASURED_DIR).is_dir() else "")
        raise ConfigError(f"--state {state}: not empty and not a learn-step state (no {SESSION_FILE}){older}")
    saved = json.loads((state / SESSION_FILE).read_text())
    for key, value in _setup(exp).items():
        if saved.get(key) != value:
            raise ConfigError(f"--state {state} was made with {key} = {saved.get(key)!r}, this call has {value!r}; "
                              "use a new state directory for a new setup")
    with np.load(state / ISSUED_FILE) as issued:
        K, v = int(issued["trial"]) - 1, issued["v"]
    if new:
        raise ConfigError(f"--new: {state} already holds a session ({K} trials, the next input is for trial {K + 1}); "
                          "drop --new to continue it, or give a new directory")
    return K, v


def _check_input(data: Path, trial: MeasuredTrial, issued: np.ndarray, k: int, dt: float, v_tol: float,
                 previous: np.ndarray | None) -> None:
    """Refuse a log whose v is not the input issued for trial ``k`` (shape (N, n)), sample by sample at the
    log's own times (each at its nearest grid time), to ``v_tol`` of the issued peak (at least 1 N·m);
    ``previous`` is the v of trial k − 1, to say when the log is that trial's again."""
    if not v_tol >= 0:
        raise ConfigError(f"measured.v_tol = {v_tol!r}: a fraction ≥ 0 of the issued input's peak")
    idx = np.rint(trial.v_times / dt).astype(int)
    inside = (idx >= 0) & (idx < issued.shape[0])
    diff = np.abs(trial.v_logged[inside] - issued[idx[inside]])
    tol = v_tol * max(1.0, float(np.abs(issued).max()))
    if diff.size and diff.max() > tol:
        i, j = np.unravel_index(np.argmax(diff), diff.shape)
        again = previous is not None and np.abs(trial.v - previous).max() <= tol
        hint = f"it is trial {k - 1}'s input: the log of trial {k - 1} again?" if again else f"is it the log of trial {k}?"
        raise ConfigError(f"{data}: v differs from the input issued for trial {k} by {diff[i, j]:.3g} N·m at "
                          f"t = {trial.v_times[inside][i]:g} s, joint {j + 1} (measured.v_tol allows {tol:.3g} N·m); "
                          f"{hint}")


def joint_names(exp: Experiment, measured: dict) -> list[str]:
    """The config's joints by name, in its order: ``measured.joints``, else a URDF plant's joint names
    (``plant.joints`` or all of the model's), else joint1 … jointn."""
    n = exp.nominal.n_joints
    plant = exp.config.plant if exp.config is not None else {}
    names = measured.get("joints")
    if names is None and plant.get("model") == "urdf":
        from flexilc.plant.urdf import load_model  # Pinocchio: only for a URDF plant

        names = plant.get("joints") or list(load_model(plant.get("robot"), plant.get("path")).names)[1:]
    names = [f"joint{i}" for i in range(1, n + 1)] if names is None else [str(x) for x in names]
    if len(names) != n or len(set(names)) != n:
        raise ConfigError(f"measured.joints = {names}: {n} distinct names, one per joint of the config, in its order")
    return names


def _history(state: Path, exp: Experiment, K: int) -> History:
    """The measured trials 1…K of a state as a History (rotor states unknown: NaN), with the torque limits
    of the config's plant."""
    loop = exp.nominal
    ref = np.stack(loop.reference.sample(loop.grid.t))
    trials = [np.load(_trial_file(state, k)) for k in range(1, K + 1)]
    nan = np.full_like(trials[0]["q"], np.nan)
    x = np.stack([np.concatenate([d["q"], d["dq"], nan, nan], axis=1) for d in trials])
    errors = np.stack([measured_errors(ref, d["q"], d["dq"], d["ddq"]) for d in trials])
    return History(t=loop.grid.t, x=x, ddq=np.stack([d["ddq"] for d in trials]), u=np.stack([d["u"] for d in trials]),
                   v=np.stack([d["v"] for d in trials]), errors=errors, reference=ref, keys=dict(exp.keys),
                   u_max=exp.loop.u_max)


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


def record_path(out: Path) -> Path:
    """The step's record beside ``out``: its name with the suffix ``.json`` (``v.json`` for ``v.parquet``)."""
    return out.with_suffix(".json")


def _write_outputs(out: Path, out_bag: Path | None, v: np.ndarray, t: np.ndarray, record: dict,
                   joints: list[str] | None, topic: str) -> None:
    """The next input to ``out`` (and ``out_bag``, a ROS 2 bag on ``topic``) and the step's record beside ``out``."""
    write_input(out, v, t)
    if out_bag is not None:
        from flexilc.io.rosbag import write_input_bag  # imports rosbags: only for a bag

        write_input_bag(out_bag, v, t, joints, topic)
    with atomic_path(record_path(out)) as tmp:
        tmp.write_text(json.dumps(record, indent=2) + "\n")


def _save_arrays(path: Path, **arrays: np.ndarray) -> None:
    """``np.savez`` of ``arrays`` to ``path``, written whole or not at all."""
    with atomic_path(path) as tmp, open(tmp, "wb") as f:  # a file object: np.savez would append .npz to the name
        np.savez(f, **arrays)


def learn_step(exp: Experiment, state: Path, data: Path | None, out: Path, measured: dict, new: bool = False,
               out_bag: Path | None = None, overrides: list[str] | None = None) -> dict:
    """Add the measured trial ``data`` to ``state`` and write the next input to ``out``.

    Parameters
    ----------
    exp : Experiment
        The learner, the nominal loop and the grid.
    state : Path
        The session's state directory (module docstring); made by the first call.
    data : Path or None
        The log of the trial the state issued its last input for: a table (.parquet, .csv) or a ROS 2
        bag directory. None on a new state: writes v_1 = 0 (trial 1 runs without learning input).
    out : Path
        The next input (.parquet or .csv); the step's record beside it (:func:`record_path`).
    measured : dict
        The ``measured.*`` config (derive, resample, jitter, v_tol, joints, topics).
    new : bool
        Start a session with ``data`` as trial 1 (its v is not checked: nothing was issued).
    out_bag : Path, optional
        Also write the next input as a ROS 2 bag (MCAP) on ``measured.topics.input``.
    overrides : list of str, optional
        The overrides ``exp`` was composed from, saved with its config for the next step (:func:`session_config`).

    Returns
    -------
    dict
        The record written beside ``out``.
    """
    state, out = Path(state), Path(out)
    loop, learner = exp.nominal, exp.learner
    grid, n = loop.grid, loop.n_joints
    opened = _open_state(state, exp, data, new)
    K, issued = opened if opened is not None else (0, None)
    bag = out_bag is not None or (data is not None and Path(data).is_dir())
    joints = joint_names(exp, measured) if bag else None  # names only a bag needs (a URDF's: loads the model)
    topic = measured["topics"]["input"]
    if data is None:
        if K:
            raise ConfigError(f"--data is required: {state} holds {K} trials, the next step needs the log of trial {K + 1}")
        v_1 = np.zeros((grid.n_samples, n))
        record = {"next_trial": 1, "measured_trial": None, "learner": exp.keys["learner"], "out": str(out),
                  "state": str(state), "created": opened is None}
        _write_outputs(out, out_bag, v_1, grid.t, record, joints, topic)
        _begin(state, exp, opened)
        _save_arrays(state / ISSUED_FILE, v=v_1, trial=np.int64(1))
        return record
    trial: MeasuredTrial = read_log(data, grid, n, loop.q_bound, measured, joints)
    k = K + 1
    if issued is not None:
        previous = np.load(_trial_file(state, K))["v"] if K else None
        _check_input(data, trial, issued, k, grid.dt, measured["v_tol"], previous)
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
    limits = _limit_input(loop, learner, trial, v_next) if loop.limited else None
    if limits is not None and limits["clipped"] is not None:
        v_next = limits.pop("v")

    _begin(state, exp, opened)
    (state / MEASURED_DIR).mkdir(parents=True, exist_ok=True)
    _save_arrays(_trial_file(state, k), q=trial.q, dq=trial.dq, ddq=trial.ddq, v=trial.v, u=trial.u)
    _save_arrays(state / STATE_FILE, v=np.stack(past_v), e=np.stack(past_e))
    history = _history(state, exp, k)
    (state / CONFIG_FILE).parent.mkdir(exist_ok=True)
    if exp.config is not None:
        OmegaConf.save(exp.config, state / CONFIG_FILE)
        if overrides is not None:
            OmegaConf.save(OmegaConf.create(list(overrides)), state / OVERRIDES_FILE)
    summary = {"max_abs_e_q": history.max_abs("e_q")[-1].tolist(), "rms_e_q": history.rms("e_q")[-1].tolist()}
    exp.save(history, state, rerun=False, source="measured", data=str(data), derived=list(trial.derived),
             n_joints=n, samples=grid.n_samples, dt=grid.dt, last_input=str(out))
    record = {"measured_trial": k, "next_trial": k + 1, "learner": exp.keys["learner"], "data": str(data),
              "derived": list(trial.derived), "out": str(out), "state": str(state), "created": opened is None,
              "summary": summary, **({"limits": limits} if limits is not None else {})}
    _write_outputs(out, out_bag, v_next, grid.t, record, joints, topic)
    _save_arrays(state / ISSUED_FILE, v=v_next, trial=np.int64(k + 1))  # last: the step is done
    return record


def _limit_input(loop, learner, trial: MeasuredTrial, v_next: np.ndarray) -> dict:
    """The driver's rule on a real arm (:mod:`flexilc.learners.limits`): under ``plant.u_max``, a learner whose rule
    is the clip has its next input clipped so that the commanded torque predicted from the logged trial,
    (u − v) + v_next, stays within ±u_max; that needs the log's commanded torque ``u``. Returns the record's
    ``limits``: ``rule``, ``clipped`` (samples × joints changed, or None when the rule does not apply or the
    log has no u, with ``why``) and, when clipped, ``v`` (the clipped input, taken out by the caller)."""
    rule = limit_rule(learner)
    if rule != CLIP:
        return {"rule": rule, "clipped": None, "why": "the learner keeps the limits itself" if rule == OWN else
                "learner.constraints=off: the drive alone clips"}
    if not np.all(np.isfinite(trial.u)):
        return {"rule": rule, "clipped": None, "why": "the log has no commanded torque u: the next input is not clipped"}
    v = clip_input(v_next, trial.u - trial.v, loop.u_max)
    return {"rule": rule, "clipped": int(np.count_nonzero(v != v_next)), "v": v}


def _begin(state: Path, exp: Experiment, opened) -> None:
    """Make the state directory and its ``session.json`` for a new session (``opened`` None)."""
    if opened is None:
        state.mkdir(parents=True, exist_ok=True)
        with atomic_path(state / SESSION_FILE) as tmp:
            tmp.write_text(json.dumps(_setup(exp), indent=2) + "\n")


def state_recording(state: Path) -> Path:
    """``run.rrd`` of a learn-step state, made from its measured trials when it is missing or older than the
    state's last step (``next_input.npz``, which a step writes last); returns its path. The file is renamed into
    place whole (:class:`~flexilc.io.atomic.PipedFile`), so it is never a partial recording.

    The recording is the one ``flexilc run`` writes for its trials (:func:`flexilc.io.rerun_log.write_recording`),
    under the config the state saved (``.hydra/config.yaml``); the rotor states, not measured, are absent.

    Raises
    ------
    ConfigError
        If the state holds no measured trial yet.
    """
    from flexilc.io.rerun_log import RRD_FILE, write_recording  # Rerun: only when the recording is asked for

    state = Path(state)
    rrd, issued = state / RRD_FILE, state / ISSUED_FILE
    with np.load(issued) as saved:
        K = int(saved["trial"]) - 1
    if not K:
        raise ConfigError(f"{state}: no measured trial yet (the state waits for the log of trial 1): nothing to view")
    if rrd.exists() and rrd.stat().st_mtime_ns >= issued.stat().st_mtime_ns:
        return rrd
    exp = Experiment.from_config(OmegaConf.load(state / CONFIG_FILE))
    return write_recording(state, _history(state, exp, K), exp.keys)

"""ROS 2 bags (rosbag2, MCAP or SQLite3 storage) as measured trials; the next input as a bag.

A bag holds one trial, recorded from its first sample, on two topics of type
``sensor_msgs/msg/JointState`` (``measured.topics``):

- ``states`` (default ``/joint_states``): ``position`` is q (rad), ``velocity`` dq (rad/s) and
  ``effort`` u (motor torque, N·m), each where the messages carry it (an empty array: not logged;
  ddq is then derived from q as for a table);
- ``input`` (default ``/flexilc/v``): ``effort`` is the learning input v (N·m) the arm applied. A
  JointState, not a ``Float64MultiArray``, because it carries a header stamp and joint names, so v
  is timed and mapped exactly as q is; :func:`write_input_bag` writes the next input in this form.

Joints are mapped by name: ``joints`` lists the config's joints in its order, a message may name
them in any order (and name others, which are ignored). Times are the messages' header stamps
(not the recording times), from the first ``states`` message: t = 0 there. Each topic's samples
then go through the checks and the resampling of a table log (:func:`flexilc.io.measured.on_grid`:
gaps, jitter beyond ``measured.jitter``, rate, horizon) and :func:`flexilc.io.measured.complete`.
:func:`read_bag` returns the same :class:`~flexilc.io.measured.MeasuredTrial` as
:func:`~flexilc.io.measured.read_measured`, for ``learn-step`` or any other reader of measured
trials. Every problem is one :class:`~flexilc.errors.ConfigError` line naming the bag, the topic and
the joint or time (s from the first ``states`` stamp, or from the topic's first message).

Needs the ``rosbags`` package (``pip install -e ".[ros]"``); without it a bag is refused in one line.
"""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import numpy as np

from flexilc.errors import ConfigError
from flexilc.io.measured import MeasuredTrial, Stamps, check_jitter, complete, on_grid
from flexilc.sim.grid import TimeGrid

JOINT_STATE = "sensor_msgs/msg/JointState"
# (message field, signal) per topic; the first of each topic is required
FIELDS = {"states": (("position", "q"), ("velocity", "dq"), ("effort", "u")), "input": (("effort", "v"),)}


def _rosbags():
    """The rosbags modules used here, or a ConfigError saying how to install them."""
    try:
        from rosbags import rosbag2, typesys
    except ImportError:
        raise ConfigError("a ROS 2 bag needs the rosbags package: pip install 'rosbags>=0.11' "
                          "(or flexilc's extra: pip install -e \".[ros]\")") from None
    return rosbag2, typesys.get_typestore(typesys.Stores.ROS2_HUMBLE)


def _topic(reader, store, path: Path, topic: str, key: str, joints: list[str]) -> tuple[np.ndarray, dict]:
    """Header stamps (ns, shape (M,), sorted) and signals (each shape (M, n), in the order of ``joints``) of
    the JointState messages on ``topic`` (``measured.topics.<key>``)."""
    connections = [c for c in reader.connections if c.topic == topic]
    if not connections:
        raise ConfigError(f"{path}: topic {topic} is not in the bag (it has {', '.join(sorted(reader.topics)) or 'none'}); "
                          f"set measured.topics.{key}")
    types = sorted({c.msgtype for c in connections})
    if types != [JOINT_STATE]:
        raise ConfigError(f"{path}: topic {topic} is {', '.join(types)}, flexilc reads {JOINT_STATE} there "
                          f"(measured.topics.{key})")
    stamps, rows, order, used = [], [], {}, None
    for connection, _, raw in reader.messages(connections=connections):
        msg = store.deserialize_cdr(raw, connection.msgtype)
        stamp = int(msg.header.stamp.sec) * 1_000_000_000 + int(msg.header.stamp.nanosec)
        at = f"topic {topic}, t = {(stamp - (stamps[0] if stamps else stamp)) * 1e-9:.6f} s"
        names = tuple(msg.name)
        if names not in order:
            missing = [j for j in joints if j not in names]
            if missing:
                raise ConfigError(f"{path}: {at}: joint {missing[0]!r} is not in the message (it names "
                                  f"{', '.join(names) or 'none'}); measured.joints lists the config's joints by name")
            order[names] = np.array([names.index(j) for j in joints])
        if used is None:  # the fields the first message carries (the required one always)
            used = [(f, s) for i, (f, s) in enumerate(FIELDS[key]) if i == 0 or len(getattr(msg, f))]
        row = []
        for field, _ in used:
            values = np.asarray(getattr(msg, field), dtype=float)
            if values.size != len(names):
                raise ConfigError(f"{path}: {at}: {field} has {values.size} values for {len(names)} joint names")
            row.append(values[order[names]])
        stamps.append(stamp)
        rows.append(row)
    if not stamps:
        raise ConfigError(f"{path}: topic {topic} has no messages")
    stamps = np.asarray(stamps, dtype=np.int64)
    sort = np.argsort(stamps, kind="stable")
    return stamps[sort], {s: np.stack([rows[i][c] for i in sort]) for c, (_, s) in enumerate(used)}


def read_bag(path: str | Path, grid: TimeGrid, joints: list[str], q_bound: float, measured: dict) -> MeasuredTrial:
    """Read and check the trial of the rosbag2 directory ``path`` (layout in the module docstring).

    Parameters
    ----------
    path : str or Path
        The bag's directory (``metadata.yaml`` and its ``.mcap`` or ``.db3`` file).
    grid : TimeGrid
        Sampling period and horizon the learner works on.
    joints : list of str
        The config's joints by name, in its order (n names).
    q_bound : float
        |q| beyond this (rad) is taken as a unit error (degrees?) and refused.
    measured : dict
        The ``measured.*`` config: ``topics``, ``derive``, ``resample``, ``jitter``.
    """
    path = Path(path)
    if not (path / "metadata.yaml").is_file():
        raise ConfigError(f"{path}: not a rosbag2 directory (no metadata.yaml)")
    rosbag2, store = _rosbags()
    topics = measured["topics"]
    try:
        with rosbag2.Reader(path) as reader:
            read = {key: _topic(reader, store, path, topics[key], key, list(joints)) for key in FIELDS}
    except ConfigError:
        raise
    except (rosbag2.ReaderError, OSError, ValueError) as exc:
        raise ConfigError(f"{path}: not a readable rosbag2 ({' '.join(str(exc).split())[:120]})") from None
    start = read["states"][0][0]
    jitter = check_jitter(measured["jitter"])
    on, times = {}, {}
    for key, (stamps, signals) in read.items():
        t = times[key] = (stamps - start) * 1e-9
        label = f"{path}: topic {topics[key]}"
        on |= on_grid(Stamps(t, label, lambda i, t=t: f"t = {t[i]:.6f} s"), signals, grid, measured["resample"], jitter)
    return complete(f"{path}: topic {topics['states']}, position", on, grid, q_bound, measured["derive"],
                    times["input"], read["input"][1]["v"])


def write_input_bag(path: str | Path, v: np.ndarray, t: np.ndarray, joints: list[str], topic: str) -> None:
    """The input v (N·m, shape (N, n)) at times ``t`` (s from 0, shape (N,)) as a rosbag2 (MCAP) directory:
    one ``sensor_msgs/msg/JointState`` per sample on ``topic``, header stamp t_k, ``name`` = ``joints``,
    ``effort`` = v_k. Replaces a bag at ``path``; anything else there is refused (never deleted)."""
    path = Path(path)
    if path.exists() and not (path / "metadata.yaml").is_file():
        raise ConfigError(f"--out-bag {path}: exists and is not a rosbag2 directory; not overwritten")
    rosbag2, store = _rosbags()
    types = store.types
    JointState, Header, Time = (types[f] for f in (JOINT_STATE, "std_msgs/msg/Header", "builtin_interfaces/msg/Time"))
    empty = np.zeros(0)
    scratch = path.parent / f".{path.name}.{os.getpid()}.tmp"
    shutil.rmtree(scratch, ignore_errors=True)
    scratch.mkdir(parents=True)
    try:
        with rosbag2.Writer(scratch / path.name, version=8, storage_plugin=rosbag2.StoragePlugin.MCAP) as writer:
            connection = writer.add_connection(topic, JOINT_STATE, typestore=store)
            for tk, vk in zip(np.rint(np.asarray(t) * 1e9).astype(np.int64), v, strict=True):
                stamp = Time(sec=int(tk // 1_000_000_000), nanosec=int(tk % 1_000_000_000))
                msg = JointState(header=Header(stamp=stamp, frame_id=""), name=list(joints), position=empty,
                                 velocity=empty, effort=np.ascontiguousarray(vk, dtype=float))
                writer.write(connection, int(tk), store.serialize_cdr(msg, JOINT_STATE))
        old = scratch / "old"
        if path.exists():
            path.rename(old)
        (scratch / path.name).rename(path)
    finally:
        shutil.rmtree(scratch, ignore_errors=True)

"""Any serial chain of revolute joints read from a URDF with Pinocchio (``pip install -e ".[urdf]"``).

The kinematic tree, the inertias and gravity come from Pinocchio's model of the file; each kept
joint gets an elastic transmission (K, J, F1, Fm from the config). A robot of the
``example-robot-data`` package is chosen by name (``robot: ur5``), a file of your own by path
(``path: my_arm.urdf``). ``joints`` keeps a subset of the joints by name; the others are locked
at ``q_locked`` (rad, default 0) and their bodies become part of their parents, as
``pinocchio.buildReducedModel`` does. The drives' torque limits ``u_max`` (N·m per kept joint) are the
URDF's effort limits unless given (a joint whose URDF sets no positive, finite effort has none).
"""

from __future__ import annotations

import os
from functools import lru_cache
from pathlib import Path

import numpy as np

from flexilc.errors import ConfigError
from flexilc.plant.chain import ElasticChain

AXES = {"JointModelRX": (1.0, 0.0, 0.0), "JointModelRY": (0.0, 1.0, 0.0), "JointModelRZ": (0.0, 0.0, 1.0)}


def _pinocchio():
    try:
        import pinocchio
    except ImportError:
        raise ConfigError('plant.model=urdf needs Pinocchio: pip install -e ".[urdf]"') from None
    return pinocchio


def load_model(robot: str | None = None, path: str | None = None):
    """Pinocchio model of an ``example-robot-data`` robot (by name) or of a URDF file (by path): a copy of the
    model this process read first (example-robot-data also loads the robot's meshes, about 0.7 s a load; a file is
    read again when its modification time or size changes)."""
    _pinocchio()
    if (robot is None) == (path is None):
        raise ConfigError("plant.model=urdf needs exactly one of plant.robot (an example-robot-data name) or plant.path")
    if path is not None:
        if not Path(path).is_file():
            raise ConfigError(f"plant.path: no URDF file at {path}")
        stat = os.stat(path)
        return _urdf_model(str(path), stat.st_mtime_ns, stat.st_size).copy()
    return _robot_model(robot).copy()


@lru_cache(maxsize=16)
def _urdf_model(path: str, mtime_ns: int, size: int):
    """The model of the URDF file at ``path`` as it was at (``mtime_ns``, ``size``): the key of the cache."""
    try:
        return _pinocchio().buildModelFromUrdf(path)
    except (RuntimeError, ValueError) as exc:
        raise ConfigError(f"plant.path: Pinocchio cannot read {path}: {str(exc).splitlines()[0]}") from None


@lru_cache(maxsize=16)
def _robot_model(robot: str):
    """The model of the example-robot-data robot ``robot``."""
    try:
        import example_robot_data
    except ImportError:
        raise ConfigError('plant.robot needs example-robot-data: pip install -e ".[urdf]"') from None
    try:
        return example_robot_data.load(robot).model
    except (ValueError, KeyError, OSError, ImportError, AttributeError) as exc:
        raise ConfigError(f"plant.robot: example-robot-data has no robot {robot!r} ({exc})") from None


def chain_from_model(model, J, K, F1=0.0, Fm=0.0, joints=None, q_locked=None, name: str = "urdf",
                     u_max=None) -> ElasticChain:
    """The elastic chain of a Pinocchio model, keeping ``joints`` (names; default all); ``u_max`` (N·m per
    kept joint) None takes the model's effort limits (``model.effortLimit``; none where not positive and finite)."""
    pin = _pinocchio()
    names = list(model.names)[1:]
    if joints is not None:
        unknown = [j for j in joints if j not in names]
        if unknown:
            raise ConfigError(f"plant.joints: {unknown[0]!r} is not a joint of {name} (joints: {', '.join(names)})")
        q_ref = np.zeros(model.nq) if q_locked is None else np.asarray(q_locked, dtype=float)
        if q_ref.shape != (model.nq,):
            raise ConfigError(f"plant.q_locked must have {model.nq} entries (one per joint of {name}), got {q_ref.size}")
        lock = [model.getJointId(j) for j in names if j not in joints]
        model = pin.buildReducedModel(model, lock, q_ref) if lock else model
    n = model.njoints - 1
    if n < 1:
        raise ConfigError(f"plant: {name} keeps no joint")
    rotation, translation, axis = np.empty((n, 3, 3)), np.empty((n, 3)), np.empty((n, 3))
    mass, com, inertia = np.empty(n), np.empty((n, 3)), np.empty((n, 3, 3))
    for i in range(1, n + 1):
        joint, jname = model.joints[i], model.names[i]
        if model.parents[i] != i - 1:
            raise ConfigError(f"plant: {name} is not a serial chain (joint {jname} hangs on joint {model.parents[i]})")
        kind = joint.shortname()
        if kind in AXES:
            axis[i - 1] = AXES[kind]
        elif kind == "JointModelRevoluteUnaligned":
            axis[i - 1] = np.asarray(joint.extract().axis, dtype=float)
        else:
            raise ConfigError(f"plant: joint {jname} of {name} is {kind}; only revolute joints are elastic joints here")
        placement, body = model.jointPlacements[i], model.inertias[i]
        rotation[i - 1], translation[i - 1] = placement.rotation, placement.translation
        mass[i - 1], com[i - 1], inertia[i - 1] = body.mass, body.lever, body.inertia
    if u_max is None:
        effort = np.asarray(model.effortLimit, dtype=float)
        u_max = np.where(np.isfinite(effort) & (effort > 0), effort, np.inf) if effort.shape == (n,) else None
    return ElasticChain(rotation=rotation, translation=translation, axis=axis, mass=mass, com=com, inertia=inertia,
                        g_world=np.asarray(model.gravity.linear, dtype=float), J=J, K=K, F1=F1, Fm=Fm, u_max=u_max,
                        name=name)


def urdf_chain(J, K, F1=0.0, Fm=0.0, robot: str | None = None, path: str | None = None, joints=None,
               q_locked=None, u_max=None) -> ElasticChain:
    """An elastic chain from a URDF (see the module docstring); J, K, F1, Fm, u_max per kept joint, SI units
    (u_max None: the URDF's effort limits)."""
    model = load_model(robot, path)
    return chain_from_model(model, J=J, K=K, F1=F1, Fm=Fm, joints=joints, q_locked=q_locked, name=robot or str(path),
                            u_max=u_max)

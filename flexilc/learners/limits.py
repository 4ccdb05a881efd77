"""Learning within the drives' torque limits: ``learner.constraints`` and the saturation-aware rule.

Who keeps the commanded torque u = feedback + v (+ feed-forward) within ±u_max, a learner's
``limit_rule`` (:func:`limit_rule`; a learner without the attribute gets :data:`CLIP`):

- :data:`OWN`: the learner itself (the constrained norm-optimal update, :mod:`flexilc.learners.constrained`);
  the driver leaves its input alone.
- :data:`CLIP`: the driver clips the learner's v_{k+1} so that the predicted commanded torque stays
  within the limits, the feedback torque of trial k+1 predicted as that of trial k (u_k − v_k):
  v_{k+1} ← clip(v_{k+1}, −u_max − (u_k − v_k), u_max − (u_k − v_k)) (:func:`clip_input`). The stored
  input is the clipped one, so a learner's memory never holds more than the drive can apply (no wind-up).
- :data:`DRIVE`: nobody (``learner.constraints=off``): v is what the law computes and the drive alone
  saturates the torque; v winds up where the law asks for more than the drive gives.

Without limits on the plant every rule leaves v as the law computes it.
"""

from __future__ import annotations

import numpy as np

from flexilc.errors import ConfigError

#: The values of ``learner.constraints``: ``auto`` (on when the plant has limits), ``on``, ``off``.
CONSTRAINTS = ("auto", "on", "off")
OWN, CLIP, DRIVE = "own", "clip", "drive"


def check_constraints(value: str, limited: bool | None = None) -> str:
    """``value`` if it is one of :data:`CONSTRAINTS`; ``on`` needs limits on the plant (``limited``,
    None when not known here). Raises ConfigError naming the value."""
    if value not in CONSTRAINTS:
        raise ConfigError(f"learner.constraints must be one of {', '.join(CONSTRAINTS)}, got {value!r}")
    if value == "on" and limited is False:
        raise ConfigError("learner.constraints=on but the plant has no torque limit (set plant.u_max, N·m per joint)")
    return value


def limit_rule(learner) -> str:
    """The learner's rule (:data:`OWN`, :data:`CLIP` or :data:`DRIVE`); :data:`CLIP` for one that declares none."""
    return getattr(learner, "limit_rule", CLIP)


def clip_input(v: np.ndarray, feedback_torque: np.ndarray, u_max: np.ndarray) -> np.ndarray:
    """v clipped so that ``feedback_torque`` + v stays within ±``u_max``.

    Parameters
    ----------
    v : ndarray, shape (N, n)
        Learning input, N·m.
    feedback_torque : ndarray, shape (N, n)
        The predicted rest of the commanded torque (feedback and feed-forward), N·m.
    u_max : ndarray, shape (n,)
        Torque limit per joint, N·m (inf: none).

    Returns
    -------
    ndarray, shape (N, n)
        The clipped input, N·m (where the feedback alone exceeds a limit, v = ±u_max − feedback, which
        brings the predicted torque back to the limit).
    """
    return np.clip(v, -u_max - feedback_torque, u_max - feedback_torque)

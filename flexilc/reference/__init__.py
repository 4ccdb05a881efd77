"""Desired link trajectories q_d(t). Each reference class derives from :class:`Reference` and names its
compiled ``evaluate(p, t, qd, dqd, ddqd)``, as a plant names its ``accel``: :mod:`flexilc.reference.cosine`
is the paper's."""

from flexilc.reference.base import Reference
from flexilc.reference.cosine import CosineReference

__all__ = ["CosineReference", "Reference"]

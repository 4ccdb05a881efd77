"""Desired link trajectories q_d(t). Each reference class derives from :class:`Reference` and names its
compiled ``evaluate(p, t, qd, dqd, ddqd)``, as a plant names its ``accel``: :mod:`flexilc.reference.cosine`
is the paper's; :mod:`flexilc.reference.piecewise` holds the polynomials between breakpoints that the septic
move and the waypoint legs (:mod:`flexilc.reference.septic`) and a table's spline (:mod:`flexilc.reference.spline`)
are made of."""

from flexilc.reference.base import Reference
from flexilc.reference.cosine import CosineReference
from flexilc.reference.piecewise import PiecewisePolynomial

__all__ = ["CosineReference", "PiecewisePolynomial", "Reference"]

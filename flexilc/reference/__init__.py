"""Desired link trajectories q_d(t). Each reference class names its compiled
``evaluate(p, t, qd, dqd, ddqd)``, as a plant names its ``accel``: :mod:`flexilc.reference.cosine`
is the paper's."""

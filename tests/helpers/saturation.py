"""Trials whose commanded torque goes beyond the drives' limits whatever the learner does: a fixed input."""

import numpy as np

from flexilc.run.driver import sample_reference, trial_errors
from flexilc.run.history import History


def saturated_history(exp, trials: int = 3, amplitude: float = 15.0) -> History:
    """``trials`` trials of ``exp``'s true loop, trial k with v = (k − 1)·amplitude·sin(2πt/T) N·m (trial 1: v = 0),
    as one History with the run keys and the loop's limits (as :meth:`Experiment.run` gives them)."""
    loop = exp.loop
    t, reference = loop.grid.t, sample_reference(loop)
    x0 = loop.initial_state()
    kept = []
    for k in range(trials):
        v = np.outer(k * amplitude * np.sin(2 * np.pi * t / t[-1]), np.ones(loop.n_joints))
        res = loop.simulate(x0, v)
        assert res.ok
        kept.append((res, v, trial_errors(loop, res.x, res.ddq, reference)))
    return History(t=t, x=np.stack([r.x for r, _, _ in kept]), ddq=np.stack([r.ddq for r, _, _ in kept]),
                   u=np.stack([r.u for r, _, _ in kept]), v=np.stack([v for _, v, _ in kept]),
                   errors=np.stack([e for _, _, e in kept]), reference=reference, keys=dict(exp.keys), u_max=loop.u_max)

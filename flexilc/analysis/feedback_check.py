"""The feedback alone, checked before trial 1: does u_1 of eq. 2 hold the nominal arm on the reference?

Two tests on the nominal closed loop with no learning input (v = 0), the loop trial 1 runs:

1. **Stable along the reference, over the trial**: at :data:`POSES` poses q_d(t_j), evenly spaced over the
   trial from its start to its end, the closed loop linearised at rest there
   (:func:`flexilc.analysis.linearize.linearize_at_rest`, δẋ = A δx) has every eigenvalue λ of A with

   .. math::

       \\operatorname{Re}\\lambda \\le \\ln(\\text{GROWTH}) / T,

   i.e. no mode of a frozen loop grows by more than :data:`GROWTH` within the trial's horizon T (the
   frozen-pose test, for a loop slowly varying along q_d; a trial is finite, so a mode as slow as the one
   the paper's link PD leaves at the end pose of the planar_chain3 preset, +0.0216 1/s, a factor 1.07 over
   3 s, is no failure).
2. **Trial 1 is no worse than standing still**: the nominal trial with v = 0 (the compiled RK4 trial,
   gravity feed-forward included) ends admissible and its error e_q = q_d − q has, on every joint,

   .. math::

       \\max_t |e_{q,i}(t)| \\le \\text{ERROR\\_FRACTION} \\cdot \\max_{i,t} |q_{d,i}(t) - q_{d,i}(0)|,

   the right-hand side (ERROR_FRACTION = 1) being the move's size: the error of an arm that stays at its
   start. A feedback that only lags stays below it (q between q_d(0) and q_d); one that overshoots, swings
   or lets the arm sag beyond the move goes above. The bound is the move's, not a fraction of it, because
   a lagging loop's error is most of a short move: on the paper's arm and link PD, max|e_q| is 0.11 of the
   move over sim.T = 3 s, 0.33 over 1 s, 0.90 over 0.2 s and 0.99 over 0.02 s. A move of zero size skips this test.

It costs one nominal trial plus POSES linearisations (by central differences, 10n right-hand sides
each): 7–16 ms on the paper's arm, about 50 ms on a three-link arm and on the UR5, of which the trial is
5, 38 and 31 ms (2 cores under load; README "A feedback for your arm"). :func:`feedback_check` returns the report run.json and
analysis.json hold as ``feedback_check``; :func:`warning` its one line when it fails. Pure: no I/O.
"""

from __future__ import annotations

import numpy as np

from flexilc.analysis.linearize import linearize_at_rest

#: Poses along the reference at which the closed loop is linearised.
POSES = 5
#: A frozen pose's mode counts as unstable when it grows by more than this factor within the trial.
GROWTH = 2.0
#: Predicted trial-1 max|e_q| beyond this fraction of the move's size fails the check.
ERROR_FRACTION = 1.0


def feedback_check(loop) -> dict:
    """The check of the module docstring on ``loop`` (a :class:`~flexilc.sim.trial.ClosedLoop`, the nominal one).

    Returns
    -------
    dict
        ``ok`` (bool: both tests pass), ``method``; ``gains``: the five rows of the law's linear form
        (P_q, P_θ in N·m/rad, D_ref, D_q, D_θ in N·m·s/rad, :class:`~flexilc.sim.feedback.LinearFeedback`) per
        joint; ``poses``: per pose ``t`` (s), the pole of largest real part (``max_real_pole`` and ``imag``, 1/s)
        and ``stable``; ``stable`` (bool: at every pose); ``trial1``:
        ``max_abs_e_q`` (rad per joint, None when the trial left the admissible set), ``diverged_t`` (s or
        None), ``move_size`` (rad, max |q_d(t) − q_d(0)|), ``threshold`` (rad, ERROR_FRACTION × move_size) and ``small`` (bool).
        :func:`flexilc.config.build.build_run` adds ``warning``, the line of :func:`warning` or None.
    """
    grid = loop.grid
    qd = loop.reference.sample(grid.t)[0]
    rate = np.log(GROWTH) / grid.T  # 1/s
    poses = []
    for j in np.linspace(0, grid.n_samples - 1, POSES).round().astype(int):
        lam = np.linalg.eigvals(linearize_at_rest(loop, qd[j])[0])
        worst = lam[np.argmax(lam.real)]
        poses.append({"t": float(grid.t[j]), "max_real_pole": float(worst.real), "imag": float(worst.imag),
                      "stable": bool(worst.real <= rate)})
    trial = loop.simulate(loop.initial_state(), np.zeros((grid.n_samples, loop.n_joints)))
    size = float(np.abs(qd - qd[0]).max())
    threshold = ERROR_FRACTION * size
    if trial.ok:
        e = np.abs(qd - trial.x[:, :loop.n_joints]).max(axis=0)
        trial1 = {"max_abs_e_q": e.tolist(), "diverged_t": None, "small": bool(size == 0 or e.max() <= threshold)}
    else:
        trial1 = {"max_abs_e_q": None, "diverged_t": float(grid.t[trial.bad_sample]), "small": False}
    stable = all(p["stable"] for p in poses)
    return {"ok": stable and trial1["small"], "stable": stable, "poses": poses,
            "trial1": {**trial1, "move_size": size, "threshold": threshold},
            "gains": np.asarray(loop.feedback.gains).tolist(),
            "method": (f"closed loop with v = 0 on the nominal model: eigenvalues of the loop linearised at rest at "
                       f"{POSES} poses q_d(t) over the trial (unstable: Re > ln {GROWTH:g} / T = {rate:.3g} 1/s, a mode growing "
                       f"{GROWTH:g}x within the trial), and the "
                       f"simulated trial 1, whose max|e_q| must stay within {ERROR_FRACTION:g} x the move's size, "
                       "max |q_d(t) - q_d(0)| over the joints (the error of an arm that stays at its start)")}


def warning(report: dict, feedback: str) -> str | None:
    """The one warning line of a failed ``report`` (:func:`feedback_check`), or None when it passed; ``feedback``
    names the law and its gains as the config gave them (``feedback.law=link_pd (k1=[100.0], …)``)."""
    if report["ok"]:
        return None
    why = []
    if not report["stable"]:
        bad = max(report["poses"], key=lambda p: p["max_real_pole"])
        why.append(f"linearised along q_d its closed loop is unstable (a pole at {bad['max_real_pole']:+.3g}"
                   f"{bad['imag']:+.3g}j 1/s at t = {bad['t']:g} s, growing {GROWTH:g}x in "
                   f"{np.log(GROWTH) / bad['max_real_pole']:.2g} s)")
    trial1 = report["trial1"]
    if trial1["diverged_t"] is not None:
        why.append(f"its trial 1 (nominal model, v = 0) leaves the admissible set at t = {trial1['diverged_t']:g} s")
    elif not trial1["small"]:
        e = ", ".join(f"{x:.3g}" for x in trial1["max_abs_e_q"])
        why.append(f"its predicted trial 1 (nominal model, v = 0) is off by max|e_q| = [{e}] rad, more than the "
                   f"move itself ({trial1['move_size']:.3g} rad: worse than an arm that stays at its start)")
    return (f"the feedback does not hold this arm on the reference before any learning: {feedback}: "
            f"{'; '.join(why)}; try feedback=designed (motor-side PD placed on the nominal model, "
            "feedback.bandwidth_hz, feedback.damping)")

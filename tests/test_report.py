"""The claim verdicts on synthetic saved runs whose error sequences are known."""

import numpy as np

from flexilc.history import History
from flexilc.io.parquet import write_history
from flexilc.io.runinfo import write_run_info
from flexilc.io.runs import find_runs
from flexilc.report import CONDITIONAL, FAILS, HOLDS, family_claims, trials_to


def fake_run(root, learner, scenario, peaks):
    """A saved run whose e_q has the given per-trial peak (both joints)."""
    K, N, n = len(peaks), 5, 2
    errors = np.zeros((K, 3, N, n))
    errors[:, 0, 2, :] = np.asarray(peaks)[:, None]
    h = History(t=np.arange(N) * 0.5, x=np.zeros((K, N, 4 * n)), ddq=np.zeros((K, N, n)), u=np.zeros((K, N, n)),
                v=np.zeros((K, N, n)), errors=errors, reference=np.zeros((3, N, n)))
    d = root / f"{learner}_{scenario}"
    d.mkdir()
    keys = {"learner": learner, "scenario": scenario, "seed": 0}
    write_history(d, h, keys)
    write_run_info(d, {**keys, "status": "complete", "trials_completed": K})


def test_verdicts_follow_the_numbers(tmp_path):
    fast, slow, growing = [0.3, 0.1, 0.05, 0.05], [0.3, 0.2, 0.09, 0.05], [0.3, 0.4, 0.5, 0.6]
    for scenario in ("nominal", "initial_error", "disturbance"):
        fake_run(tmp_path, "a1", scenario, slow)
        fake_run(tmp_path, "a3", scenario, fast)
        fake_run(tmp_path, "b1", scenario, growing)
        fake_run(tmp_path, "b3", scenario, [p * 1.5 for p in growing])
    index = {(r.learner, r.scenario): r for r in find_runs(tmp_path)}
    assert trials_to(index[("a3", "nominal")], 0.08) == 3 and trials_to(index[("b1", "nominal")], 0.08) is None
    good = {c.claim.split("] ")[1][:3]: c.verdict for c in family_claims("a", index, ["a1", "a3"], 0.08)}
    bad = {c.claim.split("] ")[1][:3]: c.verdict for c in family_claims("b", index, ["b1", "b3"], 0.08)}
    assert good == {"6.1": FAILS, "6.2": CONDITIONAL, "6.3": HOLDS}   # equal end errors; 3 vs 4 trials
    assert bad == {"6.1": FAILS, "6.2": FAILS, "6.3": FAILS}

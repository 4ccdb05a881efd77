"""The claim verdicts and the report's order on synthetic saved runs whose error sequences are known."""

import numpy as np
from omegaconf import OmegaConf

from flexilc.apps.report import CONDITIONAL, FAILS, HOLDS, family_claims, judge, trials_to, write_report
from flexilc.experiment.record import write_run_info
from flexilc.experiment.saved import find_runs
from flexilc.io.parquet import write_history
from flexilc.run.history import History


def fake_run(root, learner, scenario, peaks, name=None):
    """A saved run (in ``root / name``) whose e_q has the given per-trial peak (both joints)."""
    K, N, n = len(peaks), 5, 2
    errors = np.zeros((K, 3, N, n))
    errors[:, 0, 2, :] = np.asarray(peaks)[:, None]
    h = History(t=np.arange(N) * 0.5, x=np.zeros((K, N, 4 * n)), ddq=np.zeros((K, N, n)), u=np.zeros((K, N, n)),
                v=np.zeros((K, N, n)), errors=errors, reference=np.zeros((3, N, n)))
    d = root / (name or f"{learner}_{scenario}")
    d.mkdir()
    keys = {"learner": learner, "scenario": scenario, "seed": 0}
    write_history(d, h, keys)
    write_run_info(d, {**keys, "status": "complete", "trials_completed": K})
    (d / ".hydra").mkdir()
    OmegaConf.save({"scenario": {"name": scenario, "delta": [0.0, 0.0]}}, d / ".hydra" / "config.yaml")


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


def test_report_lists_runs_by_scenario_then_learner_as_the_claims_table(tmp_path):
    """Job folders named as reproduce names them (``<job>_<learner>_<scenario>``, jobs in preset-name
    order) sort as 0, 1, 10, 11, …, 2 as strings; the report's per-run sections must not."""
    families = {"p": ["first_order", "third_order"], "f": ["pd_q_first", "pd_q_third"]}
    also_shown = {"m": ["gradient", "norm_optimal"]}
    learners = ["first_order", "third_order", "pd_q_first", "pd_q_third", "gradient", "norm_optimal"]
    scenarios = ["nominal", "initial_error", "disturbance"]
    presets = sorted((f"sec6_{i}_{s}_{m}", m, s) for i, s in enumerate(scenarios, 1) for m in learners)
    for job, (_, learner, scenario) in enumerate(presets):
        fake_run(tmp_path, learner, scenario, [0.3, 0.1, 0.05], name=f"{job}_{learner}_{scenario}")
    runs = find_runs(tmp_path)
    path = write_report(tmp_path, judge(runs, families, 0.08, (2.5, 3.0), also_shown=also_shown), [])
    report = path.read_text()

    def pairs(section: str, prefix: str) -> list[str]:
        body = report.split(f"## {section}")[1].split("\n## ")[0]
        return [line[2:].split(":")[0] for line in body.splitlines() if line.startswith(prefix)]

    expected = [f"`{m}` / `{s}`" for s in scenarios for m in learners]
    assert [f"`{r.learner}` / `{r.scenario}`" for r in runs] != expected   # the folders' own order differs
    assert pairs("Where the remaining error sits", "- `") == expected
    assert pairs("Runs", "- `") == expected
    assert [p.strip("`") for p in pairs("The best learner per scenario", "- `")] == scenarios

"""The batch figures of flexilc bench: a small batch, its histories equal to the runs alone, timed."""

from flexilc.apps.bench_batch import batch_cost, digest
from flexilc.experiment.experiment import Experiment


def test_batch_cost_times_equal_histories():
    out = batch_cost(["trials=3"], seeds=4, repeats=1, workers=2)
    assert out["batch_equal"] is True
    assert (out["batch_runs"], out["batch_workers"]) == (4, 2)
    assert out["batch_config"] == "learner=pd_q_first scenario=disturbance trials=3"
    assert out["batch_s"] > 0 and out["one_by_one_s"] > 0 and out["trial_ms"] > 0
    assert abs(out["batch_trial_ms"] * 12 / 1e3 - out["batch_s"]) < 1e-3  # 4 runs of 3 trials


def test_the_digest_tells_runs_apart():
    exp = Experiment.from_overrides("learner=pd_q_first", "scenario=disturbance", "trials=2")
    first = exp.run()
    assert digest(first) == digest(exp.run())
    assert digest(first) != digest(Experiment.from_overrides("learner=pd_q_first", "scenario=disturbance", "trials=2",
                                                             "seed=1").run())

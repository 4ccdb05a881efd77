"""flexilc.Batch: each history equals, bit for bit, the experiment's own run; the runs overlap on threads."""

import dataclasses
import threading

import numpy as np
import pytest

from flexilc import Batch, Experiment
from flexilc.config.compose import compose_config
from flexilc.errors import ConfigError
from flexilc.run.history import History

DISTURBANCE = ["learner=pd_q_first", "scenario=disturbance", "trials=6"]
#: One of each kind of learner: eq. 7 without and with a Q-filter, the model-based laws, the constrained QP
#: under torque limits (a learner that keeps state: its linearisation, the QP's warm start and note).
MIXED = [["learner=first_order", "trials=4"], ["learner=pd_q_third", "scenario=initial_error", "trials=4"],
         ["learner=gradient", "trials=3"], ["learner=norm_optimal", "scenario=disturbance", "trials=3"],
         ["experiment=limits_paper_arm", "trials=3"]]


def same_bits(a, b) -> bool:
    a, b = np.asarray(a), np.asarray(b)
    return a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()


def assert_same_history(batch: History, alone: History) -> None:
    """Every field of the two histories equal: each array to the last bit, the outcome, keys and limits."""
    for f in dataclasses.fields(History):
        a, b = getattr(batch, f.name), getattr(alone, f.name)
        if isinstance(b, np.ndarray) or f.name == "u_max":
            assert same_bits(a, b), f.name
        else:
            assert a == b, f.name


def mixed_experiments() -> list[Experiment]:
    return [Experiment.from_overrides(*overrides) for overrides in MIXED]


@pytest.fixture(scope="module")
def seeds_and_mixed():
    """8 seeds of pd_q_first/disturbance and the mixed learners, run alone one after another (each built
    afresh, so no learner has run before), and the same experiments built again for the batch."""
    cfg = compose_config(DISTURBANCE)
    alone = [e.run() for e in [*Batch.from_config(cfg, range(8)).experiments, *mixed_experiments()]]
    return alone, [*Batch.from_overrides(*DISTURBANCE, seeds=range(8)).experiments, *mixed_experiments()]


def test_every_history_of_a_mixed_batch_equals_its_run_alone(seeds_and_mixed):
    alone, experiments = seeds_and_mixed
    finished = []
    batch = Batch(experiments, workers=2)
    assert batch.lanes() == [[i] for i in range(len(experiments))]  # all learners distinct: all in parallel
    histories = batch.run(on_run=lambda i, h: finished.append((i, h, threading.current_thread())))
    assert len(histories) == len(alone) == 13
    for h, a in zip(histories, alone, strict=True):
        assert_same_history(h, a)
    assert [h.keys["seed"] for h in histories[:8]] == [e.config.seed for e in experiments[:8]] == list(range(8))
    assert len({h.x.tobytes() for h in histories[:8]}) == 8  # the seeds' noise differs
    assert sorted(i for i, _, _ in finished) == list(range(13))
    assert all(h is histories[i] and thread is threading.main_thread() for i, h, thread in finished)


def test_the_runs_overlap_on_the_worker_threads(monkeypatch, seeds_and_mixed):
    """Two runs are under way at once: each waits after its first trial until the other got there too
    (run one after another, the first would wait in vain and the barrier break)."""
    both = threading.Barrier(2, timeout=60)
    original = Experiment.run

    def run(self, on_trial=None, should_stop=None, out=None):
        return original(self, on_trial=lambda k: k == 1 and both.wait(), should_stop=should_stop, out=out)
    monkeypatch.setattr(Experiment, "run", run)
    histories = Batch([dataclasses.replace(e, trials=2) for e in seeds_and_mixed[1][:2]], workers=2).run()
    assert [h.n_trials for h in histories] == [2, 2]


def test_experiments_sharing_a_stateful_learner_run_one_after_another_as_alone():
    """The constrained norm-optimal learner keeps its QP's warm start from run to run: experiments that share
    it run in the batch's order on one thread, so each equals the loop over them in this process."""
    base = Experiment.from_overrides("experiment=limits_paper_arm", "trials=2")
    shared = [dataclasses.replace(base, seed=s, keys={**base.keys, "seed": s}) for s in (0, 1)]
    other = Experiment.from_overrides("learner=pd_q_first", "trials=2")
    batch = Batch([shared[0], other, shared[1], other], workers=2)
    assert batch.lanes() == [[0, 2], [1], [3]]  # the frozen eq. 7 learner may run twice at once
    fresh = Experiment.from_overrides("experiment=limits_paper_arm", "trials=2")
    again = [dataclasses.replace(fresh, seed=s, keys={**fresh.keys, "seed": s}) for s in (0, 1)]
    alone = [again[0].run(), other.run(), again[1].run(), other.run()]
    for h, a in zip(batch.run(), alone, strict=True):
        assert_same_history(h, a)


def test_a_diverged_run_is_its_history_and_the_others_complete():
    stable = Experiment.from_overrides("learner=pd_q_first", "trials=3")
    wild = Experiment.from_overrides("learner=first_order", "learner.B=[1e6]", "trials=4")
    alone = wild.run()
    assert alone.status == "diverged"
    histories = Batch([stable, wild, stable], workers=2).run()
    assert_same_history(histories[1], alone)
    assert [h.status for h in histories] == ["complete", "diverged", "complete"]


def test_should_stop_interrupts_every_run():
    exp = Experiment.from_overrides("learner=pd_q_first", "trials=5")
    calls = []

    def stop():
        calls.append(1)
        return len(calls) > 2  # two trials start, then every run stops
    histories = Batch([exp] * 3, workers=2).run(should_stop=stop)
    assert all(h.status == "interrupted" for h in histories)
    assert sum(h.n_trials for h in histories) == 2


def test_an_error_in_one_run_is_raised_and_stops_the_others():
    exp = Experiment.from_overrides("learner=pd_q_first", "trials=4")
    broken = dataclasses.replace(exp, memory_budget_gb=1e-9)
    with pytest.raises(ConfigError, match="memory"):
        Batch([exp, broken, exp, exp], workers=2).run()


def test_one_worker_runs_in_the_calling_thread_in_order():
    exp = Experiment.from_overrides("learner=pd_q_first", "trials=2")
    seen = []
    histories = Batch([exp, exp], workers=1).run(on_run=lambda i, h: seen.append((i, threading.current_thread())))
    assert seen == [(0, threading.main_thread()), (1, threading.main_thread())]
    assert_same_history(histories[0], histories[1])


def test_user_mistakes_fail_with_one_line():
    for workers in (0, -1, 1.5, True):
        with pytest.raises(ConfigError, match="workers must be a whole number"):
            Batch([], workers=workers)
    exp = Experiment.from_overrides("learner=pd_q_first", "trials=200", "sim.memory_budget_gb=1")
    with pytest.raises(ConfigError, match="the histories of a batch of 8 runs held in memory would need about"):
        Batch([exp] * 8).run()
    assert Batch([]).run() == []

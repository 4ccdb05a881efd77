"""One experiment: a plant under feedback, a learner and a scenario, ready to run, analyse and save.

The command line and a notebook use the same object, so their numbers are the same::

    from flexilc import Experiment
    exp = Experiment.from_overrides("learner=pd_q_first", "trials=10")
    history = exp.run()                 # flexilc.run.history.History
    history.frame()                     # pandas view, equal to errors.parquet
    result = exp.analyze()              # flexilc.analysis.result.AnalysisResult
    exp.save(history, "outputs/notebook")

It can also be built from Python objects (``Experiment(nominal=..., loop=..., learner=..., ...)``).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from flexilc.learners import Learner
from flexilc.run.driver import RunStatus, iterate_trials, run_trials
from flexilc.run.history import History
from flexilc.run.scenario import Scenario
from flexilc.sim import ClosedLoop


@dataclass(frozen=True)
class Experiment:
    """Everything one run needs, built and checked.

    Attributes
    ----------
    nominal : ClosedLoop
        The model the learner was designed on (used by model-based learners and the analysis).
    loop : ClosedLoop
        The true closed loop of the scenario (plant factors applied).
    learner : Learner
    scenario : Scenario
    trials : int
        Number of trials, ≥ 1.
    seed : int
        Seed of the measurement noise.
    keys : dict
        Run keys stored with every result: ``learner``, ``scenario``, ``seed``.
    warnings : tuple of str
        What the build found questionable but allowed (e.g. eq. 9 does not hold), as data.
    config : DictConfig or None
        The composed config it was built from, if any (saved as ``.hydra/config.yaml`` by the CLI).
    memory_budget_gb : float or None
        Memory :meth:`run` and :meth:`analyze` may plan to allocate, GiB (``sim.memory_budget_gb``);
        None = half the machine.
    """

    nominal: ClosedLoop
    loop: ClosedLoop
    learner: Learner
    scenario: Scenario = field(default_factory=Scenario)
    trials: int = 30
    seed: int = 0
    keys: dict = field(default_factory=lambda: {"learner": "learner", "scenario": "nominal", "seed": 0})
    warnings: tuple = ()
    config: object = None
    memory_budget_gb: float | None = None

    @classmethod
    def from_config(cls, cfg) -> Experiment:
        """Build from a composed run config (see :mod:`flexilc.config.build`)."""
        from flexilc.config.build import build_run

        return cls(**build_run(cfg))

    @classmethod
    def from_overrides(cls, *overrides: str) -> Experiment:
        """Build from Hydra overrides, as ``flexilc run`` would: ``Experiment.from_overrides("learner=pd_q_first")``."""
        from flexilc.config.compose import compose_config

        return cls.from_config(compose_config(list(overrides)))

    def run(self, on_trial: Callable[[int], None] | None = None, should_stop: Callable[[], bool] | None = None) -> History:
        """Run the trials on the true closed loop and keep them all in memory; the history carries the
        run keys (see :func:`flexilc.run.driver.run_trials`; :meth:`run_to` streams to files instead)."""
        from flexilc.run.memory import budget_bytes, check_memory, run_estimate

        N, n = self.loop.grid.n_samples, self.loop.n_joints
        check_memory(run_estimate(self.trials, N, n), budget_bytes(self.memory_budget_gb),
                     f"{self.trials} trials of {N} samples × {n} joints held in memory", "lower trials or use run_to()")
        history = run_trials(self.loop, self.learner, self.scenario, self.trials, self.seed, on_trial=on_trial,
                             should_stop=should_stop)
        history.keys = dict(self.keys)
        return history

    def analyze(self, trials: int | None = None, on_step: Callable[[int, int, str], None] | None = None):
        """Convergence analysis on the nominal model (:mod:`flexilc.analysis`); returns an
        :class:`~flexilc.analysis.result.AnalysisResult`. The eq. 7 analysis for the paper's law,
        the linearised-model check for any other learner; ``on_step(done, total, label)`` is called
        as each of its steps starts (:mod:`flexilc.analysis.steps`)."""
        from flexilc.analysis.analyze import analyze
        from flexilc.analysis.any_learner import analyze_any
        from flexilc.learners import HigherOrderILC
        from flexilc.run.memory import budget_bytes, check_memory, q_filter_estimate, run_estimate

        trials = self.trials if trials is None else trials
        N, n = self.nominal.grid.n_samples, self.nominal.n_joints
        lifted_q = isinstance(self.learner, HigherOrderILC) and self.learner.q_filter is not None
        estimate = run_estimate(trials, N, n) + (q_filter_estimate(N) if lifted_q else 0.0)
        check_memory(estimate, budget_bytes(self.memory_budget_gb),
                     f"the analysis on {N} samples (the lifted Q-filter is {N} × {N})",
                     "raise sim.dt, shorten sim.T or lower trials")
        if isinstance(self.learner, HigherOrderILC):
            return analyze(self, trials=trials, on_step=on_step)
        return analyze_any(self, trials, on_step=on_step)

    def save(self, history: History, out_dir: str | Path, rerun: bool = True, histories: str = "all", **info) -> list[str]:
        """Write what ``flexilc run`` writes into ``out_dir``: ``errors.parquet`` (the trials ``histories``
        keeps: ``all``, ``last`` or ``summary`` for none), ``summary.parquet``, ``run.rrd`` (if ``rerun``) and
        ``run.json`` (the run keys, status and ``info``); returns the file names."""
        outcome = RunStatus(trials_completed=history.n_trials, **{k: getattr(history, k) for k in RunStatus().fields()})
        return self._write(out_dir, history.trials(), outcome, rerun, histories, info,
                           planned=max(self.trials, history.n_trials))

    def run_to(self, out_dir: str | Path, rerun: bool = True, histories: str = "all",
               on_trial: Callable[[int], None] | None = None, should_stop: Callable[[], bool] | None = None,
               **info) -> RunStatus:
        """Run the trials and stream each finished one to the files of :meth:`save`, so memory does not
        grow with ``trials`` (the command line's path); returns how the run ended."""
        outcome = RunStatus()
        trials = iterate_trials(self.loop, self.learner, self.scenario, self.trials, self.seed, outcome, should_stop)

        def counted():
            for trial in trials:
                yield trial
                if on_trial is not None:
                    on_trial(trial.first_trial)
        self._write(out_dir, counted(), outcome, rerun, histories, info, planned=self.trials)
        return outcome

    def _write(self, out_dir, trials, outcome: RunStatus, rerun: bool, histories: str, info: dict,
               planned: int) -> list[str]:
        """Feed ``trials`` (one-trial histories) to the Parquet and Rerun writers, then write run.json;
        ``planned`` is the number of trials the recording is laid out for."""
        from flexilc.experiment.record import RUN_FILE, write_run_info
        from flexilc.io.parquet import ParquetWriter
        from flexilc.io.rerun_log import RecordingWriter

        out_dir = Path(out_dir)
        out_dir.mkdir(parents=True, exist_ok=True)
        grid = self.loop.grid
        empty = History.empty(grid.t, np.stack(self.loop.reference.sample(grid.t)), self.keys)
        writers = [ParquetWriter(out_dir, self.keys, empty, histories)]
        if rerun:
            writers.append(RecordingWriter(out_dir, self.keys, empty.t, empty.reference, planned))
        last = None
        try:
            for trial in trials:
                for writer in writers:
                    writer.add(trial)
                last = trial
            files = writers[0].close()
            if rerun:
                files.append(writers[1].close().name)
        except BaseException:  # a failed write included: no writer leaves a partial file behind
            for writer in writers:
                writer.abort()
            raise
        if rerun:
            info = {"rrd_footer": writers[1].footer, **info}
        record = dict(self.keys, **outcome.fields(), output_dir=str(out_dir), trials_requested=self.trials,
                      learner_order=self.learner.order, warnings=list(self.warnings),
                      trials_completed=outcome.trials_completed, histories=histories, files=files)
        if last is not None:
            record["max_abs_e_q_last"] = last.max_abs("e_q")[-1].tolist()
        write_run_info(out_dir, {**record, **info})
        return [*files, RUN_FILE]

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
from dataclasses import dataclass, field, replace
from pathlib import Path

from flexilc.experiment.record import RUN_FILE, RunRecord
from flexilc.learners import Learner
from flexilc.run.driver import iterate_trials, run_trials, sample_reference
from flexilc.run.history import History
from flexilc.run.outcome import Outcome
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
        What the build found questionable but allowed (e.g. eq. 9 does not hold, a reference that needs
        more torque than plant.u_max), as data.
    feasibility : dict or None
        The motor torque the reference needs on the nominal model against the drives' limits
        (:func:`flexilc.analysis.feasibility.feasibility`), run.json's and analysis.json's ``feasibility``;
        None: computed when first written (an Experiment built from Python objects).
    feedback_check : dict or None
        Whether the feedback alone holds the nominal arm on the reference, before trial 1
        (:func:`flexilc.analysis.feedback_check.feedback_check`), run.json's and analysis.json's
        ``feedback_check``; None: computed when first written.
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
    feasibility: dict | None = None
    feedback_check: dict | None = None
    config: object = None
    memory_budget_gb: float | None = None

    @classmethod
    def from_config(cls, cfg, cache=None) -> Experiment:
        """Build from a composed run config (see :mod:`flexilc.config.build`); ``cache``, a
        :class:`~flexilc.config.build.BuildCache` kept across builds, builds the plant, the loops and their
        reports once for the configs that differ only in the learner, the seed or the trial count."""
        from flexilc.config.build import build_run

        return cls(**build_run(cfg, cache))

    @classmethod
    def from_overrides(cls, *overrides: str) -> Experiment:
        """Build from Hydra overrides, as ``flexilc run`` would: ``Experiment.from_overrides("learner=pd_q_first")``."""
        from flexilc.config.compose import compose_config

        return cls.from_config(compose_config(list(overrides)))

    def run(self, on_trial: Callable[[int], None] | None = None, should_stop: Callable[[], bool] | None = None,
            out: History | None = None) -> History:
        """Run the trials on the true closed loop and keep them all in memory; the history carries the
        run keys (see :func:`flexilc.run.driver.run_trials`, whose ``out`` is this ``out``: the
        :func:`~flexilc.run.driver.blank_run` to fill; :meth:`run_to` streams to files instead)."""
        from flexilc.run.memory import budget_bytes, check_memory, run_estimate

        N, n = self.loop.grid.n_samples, self.loop.n_joints
        check_memory(run_estimate(self.trials, N, n), budget_bytes(self.memory_budget_gb),
                     f"{self.trials} trials of {N} samples × {n} joints held in memory", "lower trials or use run_to()")
        history = run_trials(self.loop, self.learner, self.scenario, self.trials, self.seed, on_trial=on_trial,
                             should_stop=should_stop, out=out)
        history.keys, history.u_max = dict(self.keys), self.loop.u_max
        return history

    def analyze(self, trials: int | None = None, on_step: Callable[[int, int, str], None] | None = None,
                robustness=None):
        """Convergence analysis on the nominal model (:mod:`flexilc.analysis`), with the reference's feasibility
        under the torque limits; returns an :class:`~flexilc.analysis.result.AnalysisResult`. The eq. 7
        analysis for the paper's law, the linearised-model check for any other learner; ``on_step(done, total, label)`` is called
        as each of its steps starts (:mod:`flexilc.analysis.steps`). ``robustness``, a
        :class:`~flexilc.analysis.robustness.RobustnessGrid`, adds the robustness map over its plant-parameter
        factors (the result's ``robustness``; its parameter names are checked before anything runs)."""
        from flexilc.analysis.analyze import analyze
        from flexilc.analysis.any_learner import analyze_any
        from flexilc.analysis.robustness import robustness_map
        from flexilc.analysis.steps import Chain
        from flexilc.learners import HigherOrderILC
        from flexilc.run.memory import budget_bytes, check_memory, run_estimate

        trials = self.trials if trials is None else trials
        N, n = self.nominal.grid.n_samples, self.nominal.n_joints
        check_memory(run_estimate(trials, N, n), budget_bytes(self.memory_budget_gb), f"the analysis on {N} samples",
                     "raise sim.dt, shorten sim.T or lower trials")
        if robustness is not None:
            robustness.check(self.nominal.plant)
        steps = Chain(on_step, 0 if robustness is None else len(robustness.points()))
        result = (analyze(self, trials=trials, on_step=steps.first) if isinstance(self.learner, HigherOrderILC)
                  else analyze_any(self, trials, on_step=steps.first))
        robust = None if robustness is None else robustness_map(self, robustness, on_step=steps.second)
        return replace(result, feasibility=self.feasibility_report(), feedback_check=self.feedback_report(),
                       robustness=robust)

    def feasibility_report(self) -> dict:
        """:attr:`feasibility`, computed on the nominal loop when the build did not."""
        from flexilc.analysis.feasibility import feasibility

        return self.feasibility if self.feasibility is not None else feasibility(self.nominal)

    def feedback_report(self) -> dict:
        """:attr:`feedback_check`, computed on the nominal loop when the build did not."""
        from flexilc.analysis.feedback_check import feedback_check

        return self.feedback_check if self.feedback_check is not None else feedback_check(self.nominal)

    def save(self, history: History, out_dir: str | Path, rerun: bool = True, histories: str = "all", **info) -> list[str]:
        """Write what ``flexilc run`` writes into ``out_dir``: ``errors.parquet`` (the trials ``histories``
        keeps: ``all``, ``last`` or ``summary`` for none), ``summary.parquet``, ``run.rrd`` (if ``rerun``),
        any other sink of the config's ``output.sinks`` (:mod:`flexilc.experiment.sinks`) and ``run.json``
        (the run keys, the history's outcome and ``info``); returns the file names."""
        empty = History.empty(history.t, history.reference, self.keys, u_max=self.loop.u_max)
        return self._write(RunRecord(out_dir), empty, history.trials(), history.outcome, rerun, histories, info,
                           planned=max(self.trials, history.n_trials))

    def run_to(self, out_dir: str | Path, rerun: bool = True, histories: str = "all",
               on_trial: Callable[[int], None] | None = None, should_stop: Callable[[], bool] | None = None,
               record: RunRecord | None = None, sink_entries: dict | None = None, **info) -> Outcome:
        """Run the trials and stream each finished one to the files of :meth:`save`, so memory does not
        grow with ``trials`` (the command line's path); returns how the run ended. ``record`` is
        ``out_dir``'s run.json when the caller started it (``flexilc run``: ``running`` first); ``sink_entries``, the
        entries :func:`~flexilc.experiment.sinks.check_sinks` returned for the config's ``output`` node when the
        caller checked it already (a sweep's job: its check did), else they are resolved here. Each trial's
        saturated fraction counts against the true loop's torque limits (:attr:`History.u_max
        <flexilc.run.history.History.u_max>`)."""
        reference = sample_reference(self.loop)
        outcome = Outcome()
        trials = iterate_trials(self.loop, self.learner, self.scenario, self.trials, self.seed, outcome, should_stop,
                                reference)

        def counted():
            for trial in trials:
                yield trial
                if on_trial is not None:
                    on_trial(trial.first_trial)
        empty = History.empty(self.loop.grid.t, reference, self.keys, u_max=self.loop.u_max)
        self._write(record or RunRecord(out_dir), empty, counted(), outcome, rerun, histories, info, planned=self.trials,
                    entries=sink_entries)
        return outcome

    def _write(self, record: RunRecord, empty: History, trials, outcome: Outcome, rerun: bool, histories: str,
               info: dict, planned: int, entries: dict | None = None) -> list[str]:
        """Feed ``trials`` (one-trial histories) to every output sink, then write the final run.json through
        ``record``; ``empty`` is the run's grid and reference, ``planned`` the trials the outputs are laid
        out for, ``entries`` the output node's checked sinks (None: checked here)."""
        from flexilc.experiment.sinks import build_sinks, check_disk, check_sinks, disk_need, output_config

        out_dir = record.out_dir
        out_dir.mkdir(parents=True, exist_ok=True)
        output = output_config(self.config, rerun, histories)
        entries = check_sinks(output) if entries is None else entries
        # before any sink opens a file, and before the first trial is simulated
        check_disk(disk_need(entries, planned, empty.t.size, empty.reference.shape[2]), out_dir, f"{planned} trials")
        sinks = build_sinks(output, entries, out_dir, self.keys, empty, planned)
        completed, last, files, added = 0, None, [], {}
        try:
            for trial in trials:
                trial = trial if trial.u_max is not None else replace(trial, u_max=empty.u_max)
                for sink in sinks:
                    sink.add(trial)
                completed, last = completed + 1, trial
            for sink in sinks:
                names, fields = sink.close()
                files += names
                added.update(fields)
        except BaseException:  # a failed write included: no sink leaves a partial file behind
            for sink in sinks:
                sink.abort()
            raise
        fields = dict(self.keys, output_dir=str(out_dir), trials_requested=self.trials, learner_order=self.learner.order,
                      warnings=list(self.warnings), feasibility=self.feasibility_report(),
                      feedback_check=self.feedback_report(), trials_completed=completed,
                      histories=histories, files=files)
        if last is not None:
            fields["max_abs_e_q_last"] = last.max_abs("e_q")[-1].tolist()
        record.finish(outcome, **{**fields, **added, **info})
        return [*files, RUN_FILE]

"""One experiment: a plant under feedback, a learner and a scenario, ready to run, analyse and save.

The command line and a notebook use the same object, so their numbers are the same::

    from flexilc import Experiment
    exp = Experiment.from_overrides("learner=pd_q_first", "trials=10")
    history = exp.run()                 # flexilc.history.History
    history.frame()                     # pandas view, equal to errors.parquet
    result = exp.analyze()              # flexilc.analysis.result.AnalysisResult
    exp.save(history, "outputs/notebook")

It can also be built from Python objects (``Experiment(nominal=..., loop=..., learner=..., ...)``).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from flexilc.driver import run_trials
from flexilc.history import History
from flexilc.learners import Learner
from flexilc.scenario import Scenario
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

    @classmethod
    def from_config(cls, cfg) -> Experiment:
        """Build from a composed run config (see :mod:`flexilc.config.build`)."""
        from flexilc.config.build import build_run

        return build_run(cfg)

    @classmethod
    def from_overrides(cls, *overrides: str) -> Experiment:
        """Build from Hydra overrides, as ``flexilc run`` would: ``Experiment.from_overrides("learner=pd_q_first")``."""
        from flexilc.config.compose import compose_config

        return cls.from_config(compose_config(list(overrides)))

    def run(self, on_trial: Callable[[int], None] | None = None) -> History:
        """Run the trials on the true closed loop; the history carries the run keys (see :func:`flexilc.driver.run_trials`)."""
        history = run_trials(self.loop, self.learner, self.scenario, self.trials, self.seed, on_trial=on_trial)
        history.keys = dict(self.keys)
        return history

    def analyze(self, trials: int | None = None):
        """Convergence analysis on the nominal model (:mod:`flexilc.analysis`); returns an
        :class:`~flexilc.analysis.result.AnalysisResult`. The eq. 7 analysis for the paper's law,
        the linearised-model check for any other learner."""
        from flexilc.analysis.analyze import analyze
        from flexilc.analysis.any_learner import analyze_any
        from flexilc.learners import HigherOrderILC

        trials = self.trials if trials is None else trials
        return analyze(self, trials=trials) if isinstance(self.learner, HigherOrderILC) else analyze_any(self, trials)

    def save(self, history: History, out_dir: str | Path, rerun: bool = True, **info) -> list[str]:
        """Write what ``flexilc run`` writes into ``out_dir``: ``errors.parquet``, ``summary.parquet``,
        ``run.rrd`` (if ``rerun``) and ``run.json`` (the run keys, status and ``info``); returns the file names."""
        from flexilc.io.parquet import write_history
        from flexilc.io.rerun_log import write_recording
        from flexilc.io.runinfo import RUN_FILE, write_run_info

        out_dir = Path(out_dir)
        out_dir.mkdir(parents=True, exist_ok=True)
        files = write_history(out_dir, history, self.keys)
        if rerun:
            files.append(write_recording(out_dir, history, self.keys).name)
        record = dict(self.keys, status=history.status, output_dir=str(out_dir), trials_requested=self.trials,
                      learner_order=self.learner.order, warnings=list(self.warnings),
                      trials_completed=history.n_trials, files=files, diverged_trial=history.diverged_trial,
                      diverged_t=history.diverged_t, diverged_reason=history.diverged_reason)
        if history.n_trials:
            record["max_abs_e_q_last"] = history.max_abs("e_q")[-1].tolist()
        write_run_info(out_dir, {**record, **info})
        return [*files, RUN_FILE]

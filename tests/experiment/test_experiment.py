"""flexilc.Experiment: the README's Python example, run as written, equals the CLI bit for bit."""

import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from tests.helpers.cli import cli_result
from tests.helpers.groups import PAPER_ARM_JACOBIANS

README = Path(__file__).resolve().parents[2] / "README.md"


def readme_python_example() -> str:
    """The first ```python block of the README's "Python API" section."""
    text = README.read_text()
    section = text.split("## Python API", 1)[1].split("\n## ", 1)[0]
    return re.search(r"```python\n(.*?)```", section, re.S).group(1)


@pytest.mark.e2e  # flexilc run through its entry point
@PAPER_ARM_JACOBIANS
def test_readme_python_example_equals_the_cli(capsys, tmp_path, monkeypatch):
    code = readme_python_example()
    overrides = re.search(r"Experiment\.from_overrides\((.*?)\)", code, re.S).group(1)
    overrides = re.findall(r'"([^"]+)"', overrides)
    assert overrides, "the example must build from overrides"
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("MPLBACKEND", "Agg")
    namespace: dict = {}
    exec(compile(code, "README.md", "exec"), namespace)  # noqa: S102 - the README's own example
    history, result = namespace["history"], namespace["result"]
    out = tmp_path / "cli"
    res = cli_result(capsys, "run", *overrides, f"hydra.run.dir={out}", "output.rerun=false")
    assert res.returncode == 0, res.stderr
    cli = pd.read_parquet(out / "errors.parquet")
    pd.testing.assert_frame_equal(history.frame(), cli, check_exact=True)
    saved = next(tmp_path.glob("outputs/*/errors.parquet"))
    pd.testing.assert_frame_equal(pd.read_parquet(saved), cli, check_exact=True)
    # pd_q_first on the nominal arm: the lifted trial map contracts (rho < 1) but its one-trial norm
    # does not (||M_1||_2 > 1), so the error may grow before it decays; the verdict says so from these numbers
    assert overrides[0] == "learner=pd_q_first", "the expected verdict below is pd_q_first's"
    rho, bound = result.spectral_radius["value"], result.monotonic_bound["value"]
    assert rho < 1 < bound and result.order == 1
    assert result.verdict == "converges asymptotically with transient growth"
    assert f"ρ = {rho:.4g} < 1 but ‖M‖₂ = {bound:.4g} ≥ 1" in result.reason
    # the linear prediction follows the nonlinear trials, and both fall by two orders over the 10 trials
    predicted, simulated = result.predicted_norm, result.simulated_norm
    assert predicted[0] == simulated[0] and np.abs(predicted / simulated - 1).max() < 0.1
    assert simulated[-1] < 0.01 * simulated[0]
    assert result.to_json()["learner"] == overrides[0].split("=")[1]


def test_experiment_from_python_objects_runs_like_from_config():
    from flexilc import Experiment
    built = Experiment.from_overrides("learner=first_order", "trials=2")
    by_hand = Experiment(nominal=built.nominal, loop=built.loop, learner=built.learner, trials=2,
                         keys=dict(built.keys))
    a, b = built.run(), by_hand.run()
    pd.testing.assert_frame_equal(a.frame(), b.frame(), check_exact=True)
    with pytest.raises(AttributeError, match="no attribute"):
        import flexilc
        flexilc.Experimen  # noqa: B018


def test_run_to_samples_the_reference_once_and_each_trials_maxima_once(tmp_path, monkeypatch, default_setup):
    """The driver, the sinks and run.json share one sampled reference per run and one max|e| per trial."""
    import dataclasses
    import json
    from functools import cached_property

    from flexilc.run.history import History
    exp = dataclasses.replace(default_setup, trials=3)
    N = exp.loop.grid.n_samples
    reference_class, sampled, computed = type(exp.loop.reference), [], []
    sample, maxima = reference_class.sample, History.max_abs_all.func
    monkeypatch.setattr(reference_class, "sample", lambda self, t: sampled.append(len(t)) or sample(self, t))
    counted = cached_property(lambda self: computed.append(self.first_trial) or maxima(self))
    counted.__set_name__(History, "max_abs_all")
    monkeypatch.setattr(History, "max_abs_all", counted)
    exp.run_to(tmp_path)  # Parquet and Rerun: both read each trial's maxima, as run.json reads the last one's
    assert sampled.count(N) == 1 and computed == [1, 2, 3]
    summary = pd.read_parquet(tmp_path / "summary.parquet")
    last = summary[summary.trial == 3].sort_values("joint").max_abs_e_q.tolist()
    assert json.loads((tmp_path / "run.json").read_text())["max_abs_e_q_last"] == last

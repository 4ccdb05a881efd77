"""The robustness map (flexilc/analysis/robustness.py): each point judged as the nominal plant is, on the
true plant's linearised trial map, with the learner's nominal model kept. Short trials (sim.T = 0.5 s)."""

import json

import numpy as np
import pytest

from flexilc import Experiment
from flexilc.analysis.robustness import RobustnessGrid, robustness_map
from flexilc.plots.analysis import robustness_figure
from flexilc.run.driver import run_trials
from flexilc.run.scenario import Scenario
from tests.helpers.cli import cli
from tests.helpers.groups import PAPER_ARM_JACOBIANS

SHORT = "sim.T=0.5"
K = 5  # predicted (and simulated) trials


@pytest.fixture(scope="module")
def norm_optimal():
    """norm_optimal's nominal analysis and its map along J (× 0.25, × 0.6), both over K trials."""
    exp = Experiment.from_overrides("learner=norm_optimal", SHORT)
    return exp.analyze(trials=K, robustness=RobustnessGrid(params=("J",), factors=(0.25, 0.6), trials=K))


def simulated_norms(learner: str, factors: dict) -> np.ndarray:
    """‖e_q,k‖₂ of K nonlinear trials on the plant with ``factors`` (the learner keeps the nominal model), rad."""
    exp = Experiment.from_overrides(f"learner={learner}", SHORT,
                                    "+scenario.plant_factors={" + ",".join(f"{k}:{f}" for k, f in factors.items()) + "}")
    history = run_trials(exp.loop, exp.learner, Scenario(name="mismatch"), K, seed=0)
    return np.linalg.norm(history.errors[:, 0].reshape(K, -1), axis=1)


def assert_nominal_point_is_the_nominal_verdict(result):
    point = result.robustness["points"][0]
    assert point["factors"] == {}
    assert point["verdict"] == result.verdict
    assert point["monotonic_bound"] == result.monotonic_bound["value"]
    assert point["spectral_radius"] == result.spectral_radius["value"]
    assert point["predicted_norm_e_q"] == result.trials["predicted_norm_e_q"]
    norms = result.predicted_norm
    assert point["ratio_per_trial"] == pytest.approx((norms[-1] / norms[0]) ** (1 / (K - 1)), rel=1e-12)


@PAPER_ARM_JACOBIANS
def test_factor_one_reproduces_the_nominal_verdict_exactly(norm_optimal):
    assert_nominal_point_is_the_nominal_verdict(norm_optimal)


@PAPER_ARM_JACOBIANS
def test_factor_one_reproduces_an_eq7_verdict_exactly_q_filter_reused():
    """pd_q_first: ρ by Arnoldi and ‖M_1‖₂ on the non-causal map, with the map's one Q-filter matrix."""
    exp = Experiment.from_overrides("learner=pd_q_first", SHORT)
    calls = []
    result = exp.analyze(trials=K, robustness=RobustnessGrid(params=("K",), factors=(0.5,), trials=K),
                         on_step=lambda done, total, label: calls.append((done, total, label)))
    assert_nominal_point_is_the_nominal_verdict(result)
    # one progress count over the nominal analysis and then the map's two points
    total = calls[0][1]
    assert [c[0] for c in calls] == list(range(total)) and {c[1] for c in calls} == {total}
    assert [c[2] for c in calls[-2:]] == ["robustness map: nominal", "robustness map: K ×0.5"]
    assert result.robustness["points"][1]["monotonic_bound"] != result.monotonic_bound["value"]  # another plant


@PAPER_ARM_JACOBIANS
def test_a_verdict_change_along_J_agrees_with_the_nonlinear_simulation(norm_optimal):
    """A rotor 4× lighter than the model: the learner's steps overshoot, the map and the simulation diverge."""
    points = {p["factors"].get("J", 1.0): p for p in norm_optimal.robustness["points"]}
    assert points[0.25]["verdict"] == "does not converge" and points[0.6]["verdict"] == "converges monotonically"
    diverging, converging = simulated_norms("norm_optimal", {"J": 0.25}), simulated_norms("norm_optimal", {"J": 0.6})
    assert diverging[-1] > diverging[0] and np.all(np.diff(diverging[1:]) > 0) and np.all(np.diff(converging) < 0)
    # the linearised prediction follows the simulation trial by trial
    assert np.allclose(points[0.6]["predicted_norm_e_q"], converging, rtol=0.06)
    assert norm_optimal.robustness["ranges"] == {"J": [0.6, 1.0]}
    assert norm_optimal.robustness["summary"].startswith("norm_optimal converges monotonically for J in [×0.6, ×1] ")


@PAPER_ARM_JACOBIANS
def test_the_paper_law_has_rho_one_at_every_plant():
    """first_order on the acceleration channel: H_jj = 0 for every plant (no direct feedthrough), so ρ = 1 exactly."""
    exp = Experiment.from_overrides("learner=first_order", SHORT)
    grid = RobustnessGrid(params=("K", "J", "m"), factors=(0.5, 2.0), trials=3)
    out = robustness_map(exp, grid)
    assert len(out["points"]) == 7
    assert all(p["spectral_radius"] == 1.0 and p["verdict"] == "does not converge" for p in out["points"])
    assert out["ranges"] == {"K": [0.5, 2.0], "J": [0.5, 2.0], "m": [0.5, 2.0]}


@PAPER_ARM_JACOBIANS
def test_a_plant_the_simulation_cannot_step_is_a_divergent_point_that_says_why():
    """Rotors 1000× lighter: modes beyond RK4's reach at sim.dt = 1 ms, so trial 1 itself diverges."""
    exp = Experiment.from_overrides("learner=pd_q_first", SHORT)
    out = robustness_map(exp, RobustnessGrid(params=("J",), factors=(1e-3,), trials=3))
    point = out["points"][1]
    assert point["verdict"] == "does not converge" and point["ratio_per_trial"] is None
    assert "trial 1 diverged" in point["note"] and "beyond this plant's RK4 stability limit" in point["note"]
    assert out["ranges"] == {"J": [1.0, 1.0]}


def test_a_pair_outside_params_gets_its_own_axes():
    grid = RobustnessGrid(params=("K",), factors=(2.0,), pair=("K", "F1"))
    assert grid.points() == [{}, {"K": 2.0}, {"F1": 2.0}, {"K": 2.0, "F1": 2.0}]


def test_the_map_survives_json_and_redraws(norm_optimal, tmp_path):
    loaded = json.loads(json.dumps(norm_optimal.to_json()))["robustness"]
    assert loaded == norm_optimal.robustness
    assert robustness_figure(loaded, tmp_path) == ["robustness_map.png", "robustness_map.pdf"]
    assert (tmp_path / "robustness_map.png").stat().st_size > 0


class KeepOutput:
    """capsys, keeping what ``cli`` reads (it returns stderr only)."""

    def __init__(self, capsys):
        self.capsys, self.out = capsys, ""

    def readouterr(self):
        captured = self.capsys.readouterr()
        self.out = captured.out
        return captured


@pytest.mark.e2e  # flexilc analyze through its entry point
@PAPER_ARM_JACOBIANS
def test_analyze_writes_the_map_its_figure_and_its_line(capsys, tmp_path):
    kept = KeepOutput(capsys)
    code, err = cli(kept, "analyze", "learner=gradient", SHORT, "trials=3", "analyze.robustness.enabled=true",
                    "analyze.robustness.params=[J,K]", "analyze.robustness.factors=[2]", "analyze.robustness.trials=3",
                    "analyze.robustness.pair=[J,K]", f"hydra.run.dir={tmp_path}")
    assert code == 0, err
    data = json.loads((tmp_path / "analysis.json").read_text())["robustness"]
    assert [p["factors"] for p in data["points"]] == [{}, {"J": 2.0}, {"K": 2.0}, {"J": 2.0, "K": 2.0}]
    assert f"  robustness: {data['summary']} (" in kept.out and data["summary"].startswith("gradient ")
    assert "robustness_map.png" in json.loads((tmp_path / "analysis.json").read_text())["figures"]
    assert (tmp_path / "robustness_map.pdf").is_file()


@pytest.mark.parametrize("override,words", [
    ("analyze.robustness.factors=[0,2]", "analyze.robustness.factors must all be > 0 (× the nominal value), got [0.0, 2.0]"),
    ("analyze.robustness.params=[K,X]", "analyze.robustness: unknown plant parameter 'X'"),
    ("analyze.robustness.pair=[K]", "analyze.robustness.pair must be empty or two different parameters")])
@pytest.mark.e2e  # flexilc analyze through its entry point
def test_bad_grid_values_exit_2_with_one_line(capsys, tmp_path, override, words):
    code, err = cli(capsys, "analyze", SHORT, "analyze.robustness.enabled=true", override, f"hydra.run.dir={tmp_path}")
    lines = [line for line in err.strip().splitlines() if not line.startswith("flexilc: warning:")]
    assert code == 2 and len(lines) == 1 and words in lines[0], err
    assert not (tmp_path / "analysis.json").exists()

"""Arms beyond the paper's through `flexilc run`: the planar chain and the URDF UR5."""

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from omegaconf import OmegaConf

from tests.helpers.cli import cli_result
from tests.helpers.groups import CHAIN_JACOBIANS

pytestmark = pytest.mark.e2e  # flexilc run and analyze through their entry point

ROOT = Path(__file__).resolve().parents[2]


def run(capsys, out, *overrides):
    res = cli_result(capsys, "run", *overrides, f"hydra.run.dir={out}", "output.rerun=false")
    assert res.returncode == 0, res.stderr
    return pd.read_parquet(out / "errors.parquet"), pd.read_parquet(out / "summary.parquet")


def test_planar_chain_of_two_reproduces_the_papers_arm_over_30_trials(capsys, tmp_path):
    paper, _ = run(capsys, tmp_path / "paper", "learner=third_order")
    chain, _ = run(capsys, tmp_path / "chain", "plant=planar_chain", "learner=third_order")
    assert len(paper) == len(chain) == 30 * 3001 * 2
    assert np.abs(paper.e_q.to_numpy() - chain.e_q.to_numpy()).max() < 1e-10
    assert np.abs(paper.e_q).max() > 0.4, "the third-order law's error grows to ~0.66 rad: a real comparison"


def per_joint(summary, trial):
    return summary[summary.trial == trial].sort_values("joint").max_abs_e_q.to_numpy()


def test_planar_chain3_preset_halves_the_error_by_trial_10(capsys, tmp_path):
    _, summary = run(capsys, tmp_path / "pc3", "experiment=planar_chain3", "trials=10")
    first, tenth = per_joint(summary, 1), per_joint(summary, 10)
    assert len(first) == 3 and np.all(tenth <= 0.5 * first), (first, tenth)


@pytest.mark.slow  # CI time: see pyproject's slow marker
def test_urdf_ur5_preset_learns(capsys, tmp_path):
    pytest.importorskip("pinocchio", reason="the urdf extra is not installed")
    _, summary = run(capsys, tmp_path / "ur5", "experiment=urdf_ur5", "trials=3")
    first, third = per_joint(summary, 1), per_joint(summary, 3)
    assert len(first) == 6 and np.all(third <= 0.5 * first), (first, third)


@CHAIN_JACOBIANS
def test_analyze_linearises_all_three_links(capsys, tmp_path):
    res = cli_result(capsys, "analyze", "experiment=planar_chain3", "trials=3", f"hydra.run.dir={tmp_path}")
    assert res.returncode == 0, res.stderr
    out = json.loads((tmp_path / "analysis.json").read_text())
    rho = out["spectral_radius"]["value"]
    lead = out["spectral_radius"]["leading_eigenvalues"][0]
    assert abs(complex(lead["re"], lead["im"])) == pytest.approx(rho, rel=1e-12)
    assert f"spectral radius = {rho:.6g}," in res.stdout   # the number printed is the number written
    # the lifted model of the three-link arm predicts its nonlinear trials: trial 1 is the trajectory it is
    # linearised along (equal), trials 2-3 within 2 %, per joint
    predicted, simulated = (np.array(out["trials"][f"{kind}_max_abs_e_q"]) for kind in ("predicted", "simulated"))
    assert predicted.shape == simulated.shape == (3, 3)
    np.testing.assert_array_equal(predicted[0], simulated[0])
    assert out["trials"]["max_relative_gap"] < 0.02
    # the frequency map's poses are the reference's start and end, as the preset writes them
    reference = OmegaConf.load(ROOT / "experiments" / "planar_chain3.yaml").reference
    poses = out["frequency_map"]["configurations"]
    np.testing.assert_allclose(poses["start"]["q"], list(reference.q0), atol=1e-12)
    np.testing.assert_allclose(poses["end"]["q"], list(reference.q_final), atol=1e-12)
    # the preset's pd_q_first contracts (rho < 1) with transient growth (||M_1||_2 > 1)
    assert rho < 1 < out["monotonic_bound"]["value"]
    assert out["verdict"] == "converges asymptotically with transient growth"

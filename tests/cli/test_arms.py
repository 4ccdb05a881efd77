"""Arms beyond the paper's through `flexilc run`: the planar chain and the URDF UR5."""

import subprocess

import numpy as np
import pandas as pd
import pytest


def run(out, *overrides):
    res = subprocess.run(["flexilc", "run", *overrides, f"hydra.run.dir={out}", "output.rerun=false"],
                         capture_output=True, text=True, timeout=600)
    assert res.returncode == 0, res.stderr
    return pd.read_parquet(out / "errors.parquet"), pd.read_parquet(out / "summary.parquet")


def test_planar_chain_of_two_reproduces_the_papers_arm_over_30_trials(tmp_path):
    paper, _ = run(tmp_path / "paper", "learner=third_order")
    chain, _ = run(tmp_path / "chain", "plant=planar_chain", "learner=third_order")
    assert len(paper) == len(chain) == 30 * 3001 * 2
    assert np.abs(paper.e_q.to_numpy() - chain.e_q.to_numpy()).max() < 1e-10
    assert np.abs(paper.e_q).max() > 0.4, "the third-order law's error grows to ~0.66 rad: a real comparison"


def per_joint(summary, trial):
    return summary[summary.trial == trial].sort_values("joint").max_abs_e_q.to_numpy()


def test_planar_chain3_preset_halves_the_error_by_trial_10(tmp_path):
    _, summary = run(tmp_path / "pc3", "experiment=planar_chain3", "trials=10")
    first, tenth = per_joint(summary, 1), per_joint(summary, 10)
    assert len(first) == 3 and np.all(tenth <= 0.5 * first), (first, tenth)


def test_urdf_ur5_preset_learns(tmp_path):
    pytest.importorskip("pinocchio", reason="the urdf extra is not installed")
    _, summary = run(tmp_path / "ur5", "experiment=urdf_ur5", "trials=3")
    first, third = per_joint(summary, 1), per_joint(summary, 3)
    assert len(first) == 6 and np.all(third <= 0.5 * first), (first, third)


def test_analyze_works_on_a_three_link_arm(tmp_path):
    res = subprocess.run(["flexilc", "analyze", "experiment=planar_chain3", "trials=3", f"hydra.run.dir={tmp_path}"],
                         capture_output=True, text=True, timeout=600)
    assert res.returncode == 0, res.stderr
    assert "spectral radius" in res.stdout and (tmp_path / "analysis.json").exists()

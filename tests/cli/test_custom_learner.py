"""A learner written outside flexilc runs through `run` and `analyze`: a class of this module, named by
`_target_` in a YAML of a config directory of the test's own put on Hydra's search path
(``hydra.searchpath=[file://…]``), with no edit to any flexilc file."""

import json
import os
import subprocess
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

pytestmark = pytest.mark.e2e  # every test runs flexilc in a child process

ROOT = Path(__file__).resolve().parents[2]


class PTypeOnAngle:
    """v_{k+1} = v_k + gain·e_q,k: the smallest learner; it takes (and keeps) the nominal model."""

    def __init__(self, gain: float, model=None):
        self.order = 1
        self.gain = gain
        self.model = model

    def next_input(self, past_inputs, past_errors):
        assert self.model is not None and self.model.n_joints == 2
        return past_inputs[0] + self.gain * past_errors[0][0]


def flexilc(*args, cwd):
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    return subprocess.run(["flexilc", *args], capture_output=True, text=True, cwd=cwd, timeout=300, env=env)


def test_outside_learner_runs_through_run_and_analyze(tmp_path):
    (tmp_path / "conf" / "learner").mkdir(parents=True)
    (tmp_path / "conf" / "learner" / "p_type.yaml").write_text(f"_target_: {__name__}.PTypeOnAngle\nname: p_type\ngain: 3.0\n")
    args = [f"hydra.searchpath=[file://{tmp_path / 'conf'}]", "learner=p_type", "trials=3", "output.rerun=false",
            "output.progress=never"]
    res = flexilc("run", *args, f"hydra.run.dir={tmp_path / 'run'}", cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    df = pd.read_parquet(tmp_path / "run" / "errors.parquet")
    for k in (1, 2):  # v_{k+1} = v_k + 3 e_q,k, read back from the file
        a, b = (df[df.trial == i].sort_values(["k", "joint"]) for i in (k, k + 1))
        np.testing.assert_allclose(b.v.to_numpy(), a.v.to_numpy() + 3.0 * a.e_q.to_numpy(), atol=1e-12)
    res = flexilc("analyze", *args, f"hydra.run.dir={tmp_path / 'an'}", cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    out = json.loads((tmp_path / "an" / "analysis.json").read_text())
    assert out["learner"] == "p_type" and out["order"] == 1
    predicted, simulated = (np.array(out["trials"][f"{kind}_norm_e_q"]) for kind in ("predicted", "simulated"))
    # analyze simulates the nominal plant as `run` does: its norms are those of errors.parquet
    run_norms = df.groupby("trial").e_q.apply(lambda e: np.linalg.norm(e.to_numpy())).to_numpy()
    np.testing.assert_allclose(simulated, run_norms, rtol=1e-12)
    # a small P-type step stays near trial 1: the linearised model predicts the nonlinear trials to 1e-3,
    # each predicted trial lowers the error, and the verdict is the one those ratios give
    assert len(predicted) == 3 and np.abs(predicted / simulated - 1).max() < 1e-3
    ratios = predicted[1:] / predicted[:-1]
    assert np.all(ratios < 1) and out["monotonic_bound"]["value"] == ratios.max()
    assert out["verdict"] == "converges monotonically"


def test_a_target_that_cannot_be_imported_is_one_line(tmp_path):
    res = flexilc("run", "learner._target_=no.such.Learner", f"hydra.run.dir={tmp_path}", cwd=tmp_path)
    assert res.returncode == 2 and "learner._target_" in res.stderr and len(res.stderr.strip().splitlines()) == 1

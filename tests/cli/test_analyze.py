"""`flexilc analyze` through real Typer and Hydra, in this process."""

import json

import pytest

from tests.helpers.cli import cli_result
from tests.helpers.groups import PAPER_ARM_JACOBIANS

pytestmark = pytest.mark.e2e  # flexilc analyze through its entry point


@pytest.mark.parametrize("learner,verdict,scenario,progress", [
    ("first_order", "does not converge", "nominal", "auto"),
    ("pd_q_first", "converges", "disturbance", "always")])
@PAPER_ARM_JACOBIANS
def test_analyze_writes_analysis_json_with_a_verdict(capsys, tmp_path, learner, verdict, scenario, progress):
    out = tmp_path / learner
    res = cli_result(capsys, "analyze", f"learner={learner}", f"scenario={scenario}", "sim.T=0.6", "trials=8",
                     f"output.progress={progress}", f"hydra.run.dir={out}")
    assert res.returncode == 0, res.stderr
    # the scenario is not analysed, and the output says so in one line
    note = [line for line in res.stdout.splitlines() if "is not analysed" in line]
    assert note == ([] if scenario == "nominal" else
                    [f"  scenario={scenario} is not analysed: analyze uses the nominal plant, the exact initial "
                     f"state and no noise (flexilc run simulates {scenario})"])
    # progress on stderr: each step by name with `always`, nothing with `auto` off a terminal
    bar = res.stderr.replace("\r", "\n")
    if progress == "always":
        assert f"analyze {learner}" in bar and "simulating trial 8/8" in bar and "figures" in bar
    else:
        assert res.stderr == ""
    assert "monotonic bound = ‖M_1‖₂ = " in res.stdout   # first order: a norm, not a ratio over the trials
    data = json.loads((out / "analysis.json").read_text())
    for key in ("eq8_sum", "spectral_radius", "monotonic_bound", "verdict", "frequency_map"):
        assert key in data
    assert data["verdict"].startswith(verdict) and verdict in res.stdout
    assert len(data["trials"]["predicted_norm_e_q"]) == 8
    assert (out / "frequency_map.png").exists() and (out / "predicted_vs_simulated.pdf").exists()
    assert not (out / "flexilc.log").exists()   # Hydra's job log would stay empty (conf/config.yaml)


def test_analyze_an_unstable_closed_loop_exits_3_with_one_line(capsys, tmp_path):
    res = cli_result(capsys, "analyze", "feedback=paper_literal", f"hydra.run.dir={tmp_path / 'a'}")
    assert res.returncode == 3
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and "no trajectory to linearise" in lines[0]
    assert not (tmp_path / "a" / "analysis.json").exists()

import json
import subprocess

import pytest


@pytest.mark.parametrize("learner,verdict", [("first_order", "does not converge"),
                                             ("pd_q_first", "converges")])
def test_analyze_writes_analysis_json_with_a_verdict(tmp_path, learner, verdict):
    out = tmp_path / learner
    res = subprocess.run(["flexilc", "analyze", f"learner={learner}", "sim.T=0.6", "trials=8",
                          f"hydra.run.dir={out}"], capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr
    data = json.loads((out / "analysis.json").read_text())
    for key in ("eq8_sum", "spectral_radius", "monotonic_bound", "verdict", "frequency_map"):
        assert key in data
    assert data["verdict"].startswith(verdict) and verdict in res.stdout
    assert len(data["trials"]["predicted_norm_e_q"]) == 8
    assert (out / "frequency_map.png").exists() and (out / "predicted_vs_simulated.pdf").exists()


def test_analyze_an_unstable_closed_loop_exits_3_with_one_line(tmp_path):
    res = subprocess.run(["flexilc", "analyze", "feedback=paper_literal", f"hydra.run.dir={tmp_path / 'a'}"],
                         capture_output=True, text=True, timeout=300)
    assert res.returncode == 3
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and "no trajectory to linearise" in lines[0]
    assert not (tmp_path / "a" / "analysis.json").exists()

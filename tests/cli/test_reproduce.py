"""`flexilc reproduce`, `flexilc figures` and `flexilc view` through the console script."""

import subprocess

import pytest

from flexilc.cli.reproduce import figures
from flexilc.sim import ClosedLoop

pytestmark = [pytest.mark.e2e, pytest.mark.slow]  # `flexilc reproduce` in a child process, 18 runs (CI time: slow)


def flexilc(*args, **kw):
    return subprocess.run(["flexilc", *args], capture_output=True, text=True, timeout=600, **kw)


@pytest.fixture(scope="module")
def reproduced(tmp_path_factory):
    out = tmp_path_factory.mktemp("repro")
    res = flexilc("reproduce", "--out", str(out), "output.rerun=false")
    assert res.returncode == 0, res.stderr
    return out, res.stdout


def test_reproduce_writes_report_figures_and_eighteen_runs(reproduced):
    out, stdout = reproduced
    report = (out / "report.md").read_text()
    rows = [line for line in report.splitlines() if line.startswith("| [") or line.startswith("| eq. 8")]
    assert len(rows) == 7
    for row in rows:
        assert any(v in row for v in ("**holds**", "**does not hold**", "**holds only under stated conditions**"))
    assert "eq. 8" in report and "Where the remaining error sits" in report
    best = report.split("## The best learner per scenario")[1].split("##")[0]
    assert "`nominal`: `norm_optimal`" in best and "reference kink" in best
    runs = [p for p in (out / "runs").iterdir() if p.is_dir()]
    assert len(runs) == 18  # 3 scenarios x (2 paper + 2 pd_q + 2 model-based learners)
    pngs = sorted(p.name for p in (out / "figures").glob("*.png"))
    # per scenario: errors and convergence for 3 groups, and one convergence plot of every learner
    assert len(pngs) == 21 and len(list((out / "figures").glob("*.pdf"))) == 21
    assert {f"convergence_{s}_all.png" for s in ("nominal", "initial_error", "disturbance")} <= set(pngs)
    for png in pngs:
        assert f"figures/{png}" in report
    assert "report ->" in stdout


def test_figures_from_saved_parquet_alone_match_reproduce(reproduced, tmp_path, monkeypatch):
    out, _ = reproduced

    def no_simulation(*args, **kwargs):
        raise AssertionError("figures must not simulate")

    monkeypatch.setattr(ClosedLoop, "simulate", no_simulation)
    again, files = figures(out / "runs", tmp_path / "again")
    assert sorted(f for f in files if f.endswith(".png")) == sorted(p.name for p in (out / "figures").glob("*.png"))
    for name in files:
        if name.endswith(".png"):
            assert (again / name).read_bytes() == (out / "figures" / name).read_bytes(), name


def test_figures_command_on_one_run(reproduced, tmp_path):
    out, _ = reproduced
    run = sorted(p for p in (out / "runs").iterdir() if p.is_dir())[0]
    res = flexilc("figures", str(run), "--out", str(tmp_path / "f"))
    assert res.returncode == 0, res.stderr
    assert len(list((tmp_path / "f").glob("*.png"))) == 2


def test_figures_on_a_dir_without_runs_is_one_line(tmp_path):
    res = flexilc("figures", str(tmp_path))
    assert res.returncode == 2 and len(res.stderr.strip().splitlines()) == 1 and "no complete saved run" in res.stderr


def test_view_without_display_says_how(tmp_path):
    run = tmp_path / "r"
    res = flexilc("run", "trials=1", f"hydra.run.dir={run}")
    assert res.returncode == 0, res.stderr
    env = {k: v for k, v in __import__("os").environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    res = flexilc("view", str(run), env=env)
    assert res.returncode == 0 and "rerun " in res.stdout and str(run / "run.rrd") in res.stdout

"""`flexilc view` on a sweep: every job's recording, each its own recording, in one viewer, after the
sweep's comparison once collected; and the Rerun CLI of flexilc's own environment, on PATH or not."""

import os
import subprocess
import sys
from pathlib import Path

import pytest
from rerun.chunk import RrdReader

from flexilc.cli.view import recordings
from flexilc.io import webview
from tests.helpers.cli import cli_result


@pytest.mark.e2e  # flexilc view in a child process without a display
def test_a_four_job_sweep_opens_as_four_recordings(capsys, tmp_path):
    sweep = tmp_path / "sweep"
    res = cli_result(capsys, "run", "-m", "learner=first_order,third_order,pd_q_first,pd_q_third", "trials=2",
                     "output.progress=never", f"hydra.sweep.dir={sweep}")
    assert res.returncode == 0, res.stderr
    rrds = recordings([sweep])
    assert len(rrds) == 4
    ids = [entry for rrd in rrds for entry in RrdReader(rrd).recordings()]
    assert len(ids) == 4 and {e.application_id for e in ids} == {"flexilc"}
    assert len({e.recording_id for e in ids}) == 4  # distinct ids: the viewer keeps four recordings
    cmd = webview.viewer_command(rrds, 9090, 9876)
    assert cmd[-4:] == [str(p) for p in rrds] and cmd[cmd.index("--bind") + 1] == "127.0.0.1"
    out = subprocess.run(["flexilc", "view", str(sweep)], capture_output=True, text=True, timeout=60,
                         env={k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")})
    assert out.returncode == 0 and "4 recording(s)" in out.stdout
    assert all(str(p) in out.stdout for p in rrds)
    assert "`flexilc collect" in out.stderr  # the comparison of the jobs is one command away
    assert cli_result(capsys, "collect", sweep, "--no-figures").returncode == 0
    assert recordings([sweep]) == [sweep / "collected" / "sweep.rrd", *rrds]  # the comparison first


@pytest.mark.e2e  # the environment's flexilc script, off PATH
def test_the_viewer_of_flexilcs_environment_is_used_when_its_bin_is_not_on_path(capsys, tmp_path):
    """`/path/to/env/bin/flexilc view` with that bin dir off PATH (an environment not activated, pipx)
    still verifies a recording with its own Rerun CLI: a cut file is refused, not waved through."""
    flexilc = Path(sys.executable).parent / "flexilc"
    if not flexilc.exists():
        pytest.skip(f"no flexilc script beside {sys.executable}")
    run = tmp_path / "run"
    res = cli_result(capsys, "run", "trials=1", "output.progress=never", f"hydra.run.dir={run}")
    assert res.returncode == 0, res.stderr
    data = (run / "run.rrd").read_bytes()
    (tmp_path / "cut.rrd").write_bytes(data[: len(data) // 2])
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    env["PATH"] = os.defpath  # neither the environment's bin nor a shim that would find rerun
    assert subprocess.run(["sh", "-c", "command -v rerun"], env=env, capture_output=True).returncode != 0
    res = subprocess.run([str(flexilc), "view", str(tmp_path / "cut.rrd")], capture_output=True, text=True,
                         timeout=120, env=env)
    assert res.returncode == 2 and "not a complete Rerun recording" in res.stderr, (res.stdout, res.stderr)
    res = subprocess.run([str(flexilc), "view", str(run)], capture_output=True, text=True, timeout=120, env=env)
    assert res.returncode == 0 and "no display here" in res.stdout, res.stderr


@pytest.mark.e2e  # flexilc view through its entry point
def test_view_refuses_a_path_without_recordings(capsys, tmp_path):
    res = cli_result(capsys, "view", tmp_path)
    assert res.returncode == 2 and "no Rerun recording" in res.stderr and len(res.stderr.strip().splitlines()) == 1
    res = cli_result(capsys, "view", tmp_path, "--screenshot", "x.png", "--tab", "nope")
    assert res.returncode == 2 and "unknown tab 'nope'" in res.stderr

"""`flexilc view` on a sweep: every job's recording, each its own recording, in one viewer."""

import os
import subprocess

from rerun.chunk import RrdReader

from flexilc.cli.view import recordings
from flexilc.io import webview


def test_a_four_job_sweep_opens_as_four_recordings(tmp_path):
    sweep = tmp_path / "sweep"
    res = subprocess.run(["flexilc", "run", "-m", "learner=first_order,third_order,pd_q_first,pd_q_third", "trials=2",
                          "output.progress=never", f"hydra.sweep.dir={sweep}"], capture_output=True, text=True, timeout=300)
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


def test_view_refuses_a_path_without_recordings(tmp_path):
    res = subprocess.run(["flexilc", "view", str(tmp_path)], capture_output=True, text=True, timeout=60)
    assert res.returncode == 2 and "no Rerun recording" in res.stderr and len(res.stderr.strip().splitlines()) == 1
    res = subprocess.run(["flexilc", "view", str(tmp_path), "--screenshot", "x.png", "--tab", "nope"],
                         capture_output=True, text=True, timeout=60)
    assert res.returncode == 2 and "unknown tab 'nope'" in res.stderr

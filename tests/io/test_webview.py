"""The default blueprints in the real Rerun web viewer, rendered by headless Chromium.

Each view of a run's "errors" tab and of a sweep's comparison must draw data the moment the
recording opens, told from the screenshot's pixels: a view draws data when enough of its interior
is saturated colour (the viridis trial curves and bars, the jobs' lines); an empty view is white
and grey. The line naming the run, and the sweep's table of jobs, are dark text on white.
"""

import io
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest
from PIL import Image

from flexilc.io import rerun_log, webview
from flexilc.io.rerun_log import RUN_LABEL_SHARE, write_recording
from flexilc.io.sweep_recording import write_sweep_recording
from flexilc.run.driver import run_trials
from tests.helpers.experiments import setup_for
from tests.helpers.sweeps import SWEPT, sweep_tables

pytest.importorskip("websocket", reason="websocket-client (the test extra) is not installed")
if webview.find_chromium() is None:
    pytest.skip("no Chromium on this machine (Debian's chromium package)", allow_module_level=True)

pytestmark = pytest.mark.e2e  # a real browser

W, H = 960, 600
TOP, BOTTOM = 0.09, 0.05  # the viewer's top bar with the tab bar, and the time panel (fractions of H)
TOP_BAR = 0.05  # the top bar alone (a sweep's recording has no tabs)


def view_regions():
    """Interior (x0, y0, x1, y1) px of the errors tab's views: the line naming the run above, per joint
    column, e_q above two bar charts."""
    y0, y1 = TOP * H, (1 - BOTTOM) * H
    label = y0 + (y1 - y0) / (1 + RUN_LABEL_SHARE)
    out = {"run": (0, y0, W / 2, label)}
    y0 = label
    split = y0 + 0.6 * (y1 - y0)
    for j in (1, 2):
        x0, x1 = (j - 1) * W / 2, j * W / 2
        out[f"e_q{j}"] = (x0, y0, x1, split)
        out[f"max{j}"] = (x0, split, (x0 + x1) / 2, y1)
        out[f"rms{j}"] = ((x0 + x1) / 2, split, x1, y1)
    return out


def coloured_fraction(img, box, margin=0.12):
    """Share of saturated pixels inside ``box`` shrunk by ``margin`` on every side."""
    x0, y0, x1, y1 = box
    dx, dy = margin * (x1 - x0), margin * (y1 - y0)
    a = img[int(y0 + dy):int(y1 - dy), int(x0 + dx):int(x1 - dx)].astype(float)
    mx, mn = a.max(axis=2), a.min(axis=2)
    return float(np.mean((mx > 60) & ((mx - mn) / np.maximum(mx, 1) > 0.35)))


def dark_fraction(img, box):
    """Share of dark (text) pixels inside ``box``."""
    x0, y0, x1, y1 = map(int, box)
    return float(np.mean(img[y0:y1, x0:x1].max(axis=2) < 110))


def shoot(rrd, **kw):
    png = webview.screenshot([rrd], rrd.with_suffix(".png"), width=W, height=H, **kw)
    return np.asarray(Image.open(io.BytesIO(png.read_bytes())).convert("RGB"))


def run_recording(tmp_path):
    s = setup_for("learner=third_order")
    return write_recording(tmp_path, run_trials(s.loop, s.learner, s.scenario, 5, 0), s.keys)


def test_every_view_of_the_default_blueprints_draws_data(tmp_path):
    """A run's errors tab and a sweep's comparison, each in its own viewer and browser, both at once (each
    screenshot mostly waits on the page: two at a time take the wall time of one)."""
    stages = []
    jobs, summary = sweep_tables()
    with ThreadPoolExecutor(max_workers=2) as pool:
        run_shot = pool.submit(shoot, run_recording(tmp_path), on_stage=stages.append)
        sweep_shot = pool.submit(shoot, write_sweep_recording(tmp_path / "sweep.rrd", jobs, summary, SWEPT, "sweep s: 3 jobs"))
        img, sweep_img = run_shot.result(), sweep_shot.result()
    assert img.shape == (H, W, 3)
    fractions = {name: coloured_fraction(img, box) for name, box in view_regions().items() if name != "run"}
    assert all(f > 0.01 for f in fractions.values()), fractions
    assert dark_fraction(img, view_regions()["run"]) > 0.005  # the run is named on screen
    assert stages[:3] == ["starting the Rerun web viewer on 1 file(s)", "starting headless Chromium",
                          "loading the recordings; the picture is taken once it is unchanged for 6 s (at most 120 s)"]
    y0, y1 = TOP_BAR * H, (1 - BOTTOM) * H
    split, right = (y0 + y1) / 2, 0.6 * W
    fractions = {"max": coloured_fraction(sweep_img, (0, y0, right, split)),
                 "rms": coloured_fraction(sweep_img, (0, split, right, y1))}
    assert all(f > 0.005 for f in fractions.values()), fractions  # each job's line, on the trial timeline
    assert dark_fraction(sweep_img, (right, y0, W, y1)) > 0.005  # the table of the jobs


@pytest.mark.slow  # CI time: see pyproject's slow marker
def test_the_check_fails_for_the_old_wildcard_filter(tmp_path, monkeypatch):
    """With the pre-fix filter `$origin/*/e_q` (no match in Rerun 0.41) the e_q views are empty."""
    def old_filter(name, origin, legend, extra=()):
        return rerun_log.rrb.TimeSeriesView(name=name, origin=origin, contents="$origin/*/e_q")

    monkeypatch.setattr(rerun_log, "_series_view", old_filter)
    img = shoot(run_recording(tmp_path))
    fractions = {name: coloured_fraction(img, box) for name, box in view_regions().items()}
    assert fractions["e_q1"] < 0.002 and fractions["e_q2"] < 0.002, fractions
    assert fractions["max1"] > 0.01, fractions  # the bar charts still draw: the check is per view

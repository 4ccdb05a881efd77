import subprocess

import numpy as np
import pyarrow.compute as pc
from rerun.chunk import RrdReader

from flexilc.driver import run_trials
from flexilc.io.parquet import read_errors, read_summary, write_history
from flexilc.io.rerun_log import TRIAL_SERIES, write_recording
from tests.conftest import setup_for


def read_series(path):
    """entity path -> (index values, (rows, n) scalars), from the .rrd file."""
    out = {}
    for chunk in RrdReader(path).stream():
        rb = chunk.to_record_batch()
        if "Scalars:scalars" not in rb.schema.names:
            continue
        index = "time" if "time" in rb.schema.names else "trial"
        idx = rb.column(index)
        values = np.array(rb.column("Scalars:scalars").to_pylist())
        ent = chunk.entity_path.lstrip("/")
        if index == "time":
            idx = pc.cast(idx, "int64").to_numpy() * 1e-9
        else:
            idx = idx.to_numpy()
        prev = out.get(ent)
        out[ent] = (idx, values) if prev is None else (np.concatenate([prev[0], idx]), np.vstack([prev[1], values]))
    return out


def test_rrd_series_equal_the_parquet_values(tmp_path):
    s = setup_for("learner=third_order", "scenario=disturbance")
    h = run_trials(s.loop, s.learner, s.scenario, 4, 3)
    write_history(tmp_path, h, s.keys)
    path = write_recording(tmp_path, h, s.keys)
    series = read_series(path)
    df = read_errors(tmp_path)
    for k in (1, 4):
        for name in ("e_q", "e_dq", "e_ddq", "v"):
            t, vals = series[f"trials/{k:03d}/{name}"]
            order = np.argsort(t, kind="stable")
            wide = df[df.trial == k].pivot(index="k", columns="joint", values=name).to_numpy()
            np.testing.assert_array_equal(vals[order], wide)
            np.testing.assert_allclose(t[order], h.t, atol=1e-9)
        for name in TRIAL_SERIES:
            assert f"trials/{k:03d}/{name}" in series
    np.testing.assert_array_equal(series["trials/002/q"][1][np.argsort(series["trials/002/q"][0])], h.x[1, :, :2])
    trial, max_abs = series["metrics/max_abs_e_q"]
    summary = read_summary(tmp_path).pivot(index="trial", columns="joint", values="max_abs_e_q")
    np.testing.assert_array_equal(trial, [1, 2, 3, 4])
    np.testing.assert_array_equal(max_abs, summary.to_numpy())
    res = subprocess.run(["rerun", "rrd", "verify", str(path)], capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr


def test_default_blueprint_opens_on_the_error_plots(tmp_path):
    s = setup_for()
    path = write_recording(tmp_path, run_trials(s.loop, s.learner, s.scenario, 2, 0), s.keys)
    reader = RrdReader(path)
    assert len(reader.blueprints()) == 1
    values = []
    for chunk in reader.stream(store=reader.blueprints()[0]):
        rb = chunk.to_record_batch()
        for name in ("ViewContents:query", "ViewBlueprint:space_origin"):
            if name in rb.schema.names:
                values += [v for row in rb.column(name).to_pylist() for v in row]
    assert "$origin/*/e_q" in values and "/trials" in values and "/metrics/max_abs_e_q" in values

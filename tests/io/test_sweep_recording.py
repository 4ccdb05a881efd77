"""sweep.rrd: every job's error per trial in one recording, read back from the file."""

import numpy as np
from rerun.chunk import RrdReader

from flexilc.io.sweep_recording import APPLICATION_ID, write_sweep_recording
from tests.helpers.recordings import blueprint_views, read_series
from tests.helpers.sweeps import SWEPT, sweep_tables


def test_each_job_is_one_line_of_log10_worst_joint_error_per_trial(tmp_path):
    jobs, summary = sweep_tables()
    path = write_sweep_recording(tmp_path / "sweep.rrd", jobs, summary, SWEPT, "sweep s: 3 jobs")
    assert [r.application_id for r in RrdReader(path).recordings()] == [APPLICATION_ID]  # not the runs' blueprint
    series = read_series(path)
    assert sorted(series) == ["log10_max_abs_e_q/job_0", "log10_max_abs_e_q/job_1",
                              "log10_rms_e_q/job_0", "log10_rms_e_q/job_1"]  # job 2 has no trial
    trial, values = series["log10_max_abs_e_q/job_0"]
    np.testing.assert_array_equal(trial, [1, 2, 3])
    np.testing.assert_allclose(values[:, 0], np.log10([0.2, 0.02, 0.002]))  # joint 2 is the worst
    trial, values = series["log10_rms_e_q/job_1"]
    np.testing.assert_allclose(values[:, 0], np.log10([0.1, 0.2]))
    names, text = {}, ""
    for chunk in RrdReader(path).stream():
        rb = chunk.to_record_batch()
        if "SeriesLines:names" in rb.schema.names:
            names[chunk.entity_path.lstrip("/")] = rb.column("SeriesLines:names").to_pylist()[0][0]
        if "TextDocument:text" in rb.schema.names:
            text = rb.column("TextDocument:text").to_pylist()[0][0]
    assert names["log10_max_abs_e_q/job_1"] == "job 1: learner=gradient, learner.B=1.0"
    lines = text.splitlines()
    assert lines[0] == "sweep s: 3 jobs"
    assert lines[2].split() == ["job", "colour", "learner.B", "learner", "scenario", "status", "trials", "final",
                                "max|e_q|", "(rad)"]
    assert lines[3].split() == ["0", "blue", "40.0", "pd_q_first", "nominal", "complete", "3", "0.004"]
    assert lines[5].split() == ["2", "green", "2.0", "gradient", "nominal", "not", "started"]
    entities = {c.entity_path for c in RrdReader(path).stream()}
    origins = [v["ViewBlueprint:space_origin"][0] for v in blueprint_views(path).values()
               if "ViewBlueprint:space_origin" in v]
    assert sorted(origins) == ["/jobs", "/log10_max_abs_e_q", "/log10_rms_e_q"]
    assert all(any(e == o or e.startswith(o + "/") for e in entities) for o in origins)

import subprocess

import numpy as np
import pytest
from rerun.chunk import RrdReader

from flexilc.io.parquet import read_errors, read_summary, write_history
from flexilc.io.rerun_log import RUN_LABEL, TRIAL_SERIES, run_name, trial_color, trial_path, write_recording
from flexilc.run.driver import run_trials
from tests.helpers.experiments import setup_for
from tests.helpers.recordings import blueprint_views, read_series
from tests.helpers.saturation import saturated_history


def rgb(packed):
    """0xRRGGBBAA -> [r, g, b]."""
    return [(packed >> 24) & 255, (packed >> 16) & 255, (packed >> 8) & 255]


def test_rrd_series_equal_the_parquet_values(tmp_path):
    s = setup_for("learner=third_order", "scenario=disturbance")
    h = run_trials(s.loop, s.learner, s.scenario, 4, 3)
    write_history(tmp_path, h, s.keys)
    path = write_recording(tmp_path, h, s.keys)
    series = read_series(path)
    df = read_errors(tmp_path)
    for k in (1, 4):
        for name in ("e_q", "e_dq", "e_ddq", "v"):
            wide = df[df.trial == k].pivot(index="k", columns="joint", values=name).to_numpy()
            for j in (1, 2):
                t, vals = series[trial_path(name, j, k, 4)]
                order = np.argsort(t, kind="stable")
                np.testing.assert_array_equal(vals[order, 0], wide[:, j - 1])
                np.testing.assert_allclose(t[order], h.t, atol=1e-9)
        for name in TRIAL_SERIES:
            assert trial_path(name, 2, k, 4) in series
    t, q2 = series[trial_path("q", 1, 2, 4)]
    np.testing.assert_array_equal(q2[np.argsort(t), 0], h.x[1, :, 0])
    summary = read_summary(tmp_path).pivot(index="trial", columns="joint", values="max_abs_e_q")
    for j in (1, 2):
        trial, max_abs = series[f"metrics/max_abs_e_q/joint_{j}"]
        np.testing.assert_array_equal(trial, [1, 2, 3, 4])
        np.testing.assert_array_equal(max_abs[:, 0], summary[j].to_numpy())
    res = subprocess.run(["rerun", "rrd", "verify", str(path)], capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr


def test_series_carry_the_trial_in_name_and_colour(tmp_path):
    s = setup_for()
    path = write_recording(tmp_path, run_trials(s.loop, s.learner, s.scenario, 3, 0), s.keys)
    names, colors = {}, {}
    for chunk in RrdReader(path).stream():
        rb = chunk.to_record_batch()
        ent = chunk.entity_path.lstrip("/")
        if "SeriesLines:names" in rb.schema.names and ent.startswith("trials/e_q/joint_1/"):
            names[ent] = rb.column("SeriesLines:names").to_pylist()[0][0]
            colors[ent] = rb.column("SeriesLines:colors").to_pylist()[0][0]
    assert names == {f"trials/e_q/joint_1/00{k}": f"trial {k} · joint 1" for k in (1, 2, 3)}
    expected = np.array([trial_color(k, 3) for k in (1, 2, 3)])
    for k in (1, 2, 3):  # viridis from dark blue to yellow
        assert rgb(colors[f"trials/e_q/joint_1/00{k}"]) == expected[k - 1].tolist()
    assert expected[0, 2] > expected[0, 1] and expected[2, 0] > 200 and expected[2, 1] > 200


def test_every_blueprint_view_matches_logged_entities(tmp_path):
    s = setup_for()
    path = write_recording(tmp_path, run_trials(s.loop, s.learner, s.scenario, 2, 0), s.keys)
    entities = {c.entity_path for c in RrdReader(path).stream()}
    origins = [v["ViewBlueprint:space_origin"][0] for v in blueprint_views(path).values()
               if "ViewBlueprint:space_origin" in v]
    assert len(origins) == 6 + 4 + 2 + 4 + 6 + 5  # the errors, inputs, tracking, rates and step tabs, and
    assert origins.count(f"/{RUN_LABEL}") == 5     # in each tab the line naming the run
    for origin in origins:
        assert any(e == origin or e.startswith(origin + "/") for e in entities), origin
    queries = [q for v in blueprint_views(path).values() for q in v.get("ViewContents:query", [])]
    assert queries and all(q.startswith("$origin/**") or "*" not in q for q in queries), queries


def test_per_trial_bars_are_digits_of_accuracy_in_the_trials_colours_and_the_run_is_named(tmp_path):
    s = setup_for()
    h = run_trials(s.loop, s.learner, s.scenario, 3, 0)
    run_dir = tmp_path / "7_learner=third_order"  # a sweep job's directory
    run_dir.mkdir()
    path = write_recording(run_dir, h, s.keys)
    bars, text = {}, None
    for chunk in RrdReader(path).stream():
        rb = chunk.to_record_batch()
        ent = chunk.entity_path.lstrip("/")
        if ent.startswith("per_trial/digits_max_abs_e_q/joint_2/"):
            bars[ent] = (rb.column("BarChart:abscissa").to_pylist()[0][0]["buffer"],
                         rb.column("BarChart:values").to_pylist()[0][0]["buffer"],
                         rgb(rb.column("BarChart:color").to_pylist()[0][0]))
        if ent == RUN_LABEL:
            text = rb.column("TextDocument:text").to_pylist()[0][0]
    digits = -np.log10(h.max_abs("e_q")[:, 1])  # taller is a smaller error
    colors = np.array([trial_color(k, 3) for k in (1, 2, 3)])
    assert bars == {f"per_trial/digits_max_abs_e_q/joint_2/00{k}": ([k], [digits[k - 1]], colors[k - 1].tolist())
                    for k in (1, 2, 3)}
    assert text == f"**{run_name(s.keys, run_dir)}**" and "7_learner=third_order" in text
    assert run_name(s.keys, run_dir).startswith(f"{s.keys['learner']} · {s.keys['scenario']} · seed {s.keys['seed']}")


def test_the_torque_limits_and_the_saturated_fraction_are_logged_as_the_summary_has_them(tmp_path):
    """plant.u_max=[20]: ±20 N·m lines beside u in the inputs tab, and the per-trial peak |u| and saturated
    fraction on the trial timeline equal to summary.parquet's; an unlimited run logs no limit line."""
    s = setup_for("plant.u_max=[20]", "sim.T=1.0")
    h = saturated_history(s)
    assert h.sat_frac[1:].min() > 0  # the inputs drive the torque beyond the limit
    write_history(tmp_path, h, s.keys)
    series = read_series(write_recording(tmp_path, h, s.keys))
    summary = read_summary(tmp_path)
    for j in (1, 2):
        for side, sign in (("upper", 1), ("lower", -1)):
            t, limit = series[f"limits/u_max/joint_{j}/{side}"]
            np.testing.assert_array_equal(limit[:, 0], [sign * 20.0] * 2)
            np.testing.assert_allclose(t, [0.0, 1.0], atol=1e-9)
        for name in ("max_abs_u", "sat_frac"):
            trial, values = series[f"metrics/{name}/joint_{j}"]
            np.testing.assert_array_equal(values[:, 0], summary[summary.joint == j].sort_values("trial")[name])
    reader = RrdReader(tmp_path / "run.rrd")
    queries = [q for chunk in reader.stream(store=reader.blueprints()[0]) for rb in [chunk.to_record_batch()]
               if "ViewContents:query" in rb.schema.names for row in rb.column("ViewContents:query").to_pylist() for q in row]
    assert {"/limits/u_max/joint_2/upper", "/limits/u_max/joint_2/lower"} <= set(queries)
    free = setup_for("sim.T=0.2", "trials=1")
    (tmp_path / "free").mkdir()
    assert not any(e.startswith("limits/") for e in read_series(write_recording(tmp_path / "free", free.run(), free.keys)))


@pytest.mark.parametrize("n_trials", [1, 2, 7, 30, 1000])
def test_each_trials_colour_is_its_place_on_viridis_from_first_to_last(n_trials):
    """trial_color(k, K) is viridis at np.linspace(0, 1, K)[k − 1], bit for bit, one trial at a time (a run planned
    for 10⁹ trials built a table of 10⁹ colours before its first trial)."""
    from matplotlib import colormaps
    s = np.linspace(0.0, 1.0, n_trials) if n_trials > 1 else np.zeros(1)
    table = (colormaps["viridis"](s)[:, :3] * 255).round().astype(np.uint8)
    np.testing.assert_array_equal(np.array([trial_color(k, n_trials) for k in range(1, n_trials + 1)]), table)
    ends = [trial_color(1, 10**9).tolist(), trial_color(10**9, 10**9).tolist()]  # 10⁹ planned: the same two ends
    assert ends == [table[0].tolist(), table[-1].tolist()] if n_trials > 1 else ends[0] == table[0].tolist()

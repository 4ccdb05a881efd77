"""The comparison figures of a single saved run: which trials they show, their axes, titles and names."""

from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest

from flexilc.experiment.experiment import Experiment
from flexilc.experiment.saved import find_runs
from flexilc.plots import trials as trial_plots
from tests.helpers.saturation import saturated_history

SHOWN = [1, 2, 5, 10, 20, 30]  # conf/reproduce.yaml's shown_trials
FAMILIES = {"paper": ["first_order", "third_order"], "flexilc": ["pd_q_first", "pd_q_third"]}


@pytest.fixture(scope="module")
def figures(tmp_path_factory):
    """render_all on one 8-trial pd_q_first run (max|e_q| 0.24 -> 0.003 rad: two decades), with each
    figure kept before it is closed: {file stem: Figure}, and the written file names."""
    out = tmp_path_factory.mktemp("run")
    exp = Experiment.from_overrides("learner=pd_q_first", "trials=8")
    exp.save(exp.run(), out, rerun=False)
    kept = {}
    real_save = trial_plots.save

    def keep(fig, out_dir, stem):
        fig.canvas.draw()  # tick labels are made at draw time
        kept[stem] = fig
        return real_save(fig, out_dir, stem)

    mp = pytest.MonkeyPatch()
    mp.setattr(trial_plots, "save", keep)
    try:
        files = trial_plots.render_all(find_runs(out), FAMILIES, SHOWN, out / "figures")
    finally:
        mp.undo()
    return kept, files


def test_a_single_run_is_named_after_its_learner_and_shows_its_last_trial(figures):
    kept, files = figures
    assert files == ["errors_nominal_pd_q_first.png", "convergence_nominal_pd_q_first.png",
                     "errors_nominal_pd_q_first.pdf", "convergence_nominal_pd_q_first.pdf"]
    legend = kept["errors_nominal_pd_q_first"].axes[0].get_legend()
    assert [t.get_text() for t in legend.get_texts()] == ["trial 1", "trial 2", "trial 5", "trial 8"]
    assert kept["errors_nominal_pd_q_first"].axes[0].get_title() == "pd_q_first — nominal"
    assert kept["convergence_nominal_pd_q_first"]._suptitle.get_text() == \
        "convergence of pd_q_first — scenario nominal"


def test_trial_axes_have_whole_trials_and_log_axes_label_within_each_decade(figures):
    kept, _ = figures
    for ax in kept["convergence_nominal_pd_q_first"].axes:
        low, high = ax.get_xlim()
        ticks = [x for x in ax.get_xticks() if low <= x <= high]
        assert ticks and all(float(x).is_integer() for x in ticks), ticks
        low, high = ax.get_ylim()
        labels = {t.get_text(): t.get_position()[1] for t in ax.yaxis.get_ticklabels(which="both")
                  if t.get_text() and low <= t.get_position()[1] <= high}
        assert np.log10(high / low) > 2  # the run spans two decades ...
        assert len(labels) >= 6, labels  # ... labelled at 1, 2 and 5 times each power of ten
        assert all(float(text) == pytest.approx(y) for text, y in labels.items()), labels  # plain numbers


def test_a_run_with_torque_limits_gets_the_torque_figure(tmp_path):
    """plant.u_max=[20]: torque_<scenario>_<learner> shows the peak commanded |u| of each trial (the summary's
    max_abs_u) against a dashed line at 20 N·m, and the saturated fraction in percent."""
    exp = Experiment.from_overrides("plant.u_max=[20]", "sim.T=1.0", "trials=3")
    exp.save(saturated_history(exp), tmp_path, rerun=False)
    kept = {}
    mp = pytest.MonkeyPatch()
    mp.setattr(trial_plots, "save", lambda fig, out_dir, stem: kept.setdefault(stem, fig) and [f"{stem}.png"])
    try:
        run = find_runs(tmp_path)[0]
        files = trial_plots.render_all([run], {}, [1], tmp_path / "figures")
    finally:
        mp.undo()
    assert "torque_nominal_third_order.png" in files
    axes = np.array(kept["torque_nominal_third_order"].axes).reshape(2, 2)
    s = run.summary
    for j in (0, 1):
        peak, limit = axes[0, j].get_lines()
        np.testing.assert_array_equal(peak.get_ydata(), s[s.joint == j + 1].sort_values("trial").max_abs_u)
        assert list(limit.get_ydata()) == [20.0, 20.0] and limit.get_linestyle() == "--"
        np.testing.assert_allclose(axes[1, j].get_lines()[0].get_ydata(), 100 * s[s.joint == j + 1].sort_values("trial").sat_frac)
    assert s.sat_frac.max() > 0


@pytest.mark.e2e  # worker processes
def test_figures_drawn_in_worker_processes_are_the_files_drawn_in_this_one(tmp_path):
    """render_all(workers=2) hands each figure to a process of its own pool: the same names in the same
    order and the same PNG bytes as drawn one after another here (two scenarios: four figures and two torque tasks
    that draw none, the runs having no torque limit)."""
    out = tmp_path / "runs"
    for learner, scenario in (("pd_q_first", "nominal"), ("pd_q_third", "nominal"), ("pd_q_first", "initial_error")):
        exp = Experiment.from_overrides(f"learner={learner}", f"scenario={scenario}", "trials=3", "sim.T=1.0")
        exp.save(exp.run(), out / f"{learner}_{scenario}", rerun=False)
    here = trial_plots.render_all(find_runs(out), FAMILIES, SHOWN, tmp_path / "here")
    pools = []
    real_pool = trial_plots.ProcessPoolExecutor
    mp = pytest.MonkeyPatch()
    mp.setattr(trial_plots, "ProcessPoolExecutor", lambda **kw: pools.append(kw["max_workers"]) or real_pool(**kw))
    try:
        pooled = trial_plots.render_all(find_runs(out), FAMILIES, SHOWN, tmp_path / "pooled", workers=2)
    finally:
        mp.undo()
    assert pools == [2], "the figures were drawn by a pool of two workers"
    assert len(trial_plots.figure_tasks(find_runs(out), FAMILIES, SHOWN)) == 3 * trial_plots.POOL_MIN_FIGURES  # and torque
    assert pooled == here and len(here) == 8, here  # per scenario errors and convergence, PNG and PDF
    for name in (f for f in here if f.endswith(".png")):
        assert (tmp_path / "pooled" / name).read_bytes() == (tmp_path / "here" / name).read_bytes(), name


def test_the_convergence_title_of_many_learners_stays_clear_of_the_legend(tmp_path, monkeypatch):
    """Six learners on one axis (reproduce's convergence_<scenario>_all): the title counts them (the legend
    names them) and its box does not overlap the legend's, as it did when it named all six."""
    names = ["first_order", "third_order", "pd_q_first", "pd_q_third", "gradient", "norm_optimal"]
    trials = np.arange(1, 11)
    runs = [SimpleNamespace(learner=name, scenario="disturbance", summary=pd.DataFrame(
        {"trial": np.tile(trials, 2), "joint": np.repeat([1, 2], 10),
         "max_abs_e_q": np.tile(0.2 / trials ** (i + 1), 2), "rms_e_q": np.tile(0.1 / trials ** (i + 1), 2)}))
        for i, name in enumerate(names)]
    kept = []
    monkeypatch.setattr(trial_plots, "save", lambda fig, out_dir, stem: kept.append(fig) or [])
    trial_plots.convergence_figure(runs, tmp_path, "convergence_disturbance_all")
    fig = kept[0]
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    title, legend = fig._suptitle.get_window_extent(renderer), fig.legends[0].get_window_extent(renderer)
    assert not title.overlaps(legend), (title, legend)
    assert fig._suptitle.get_text() == "convergence of 6 learners — scenario disturbance"
    assert len(fig.legends[0].get_texts()) == 12

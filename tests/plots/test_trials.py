"""The comparison figures of a single saved run: which trials they show, their axes, titles and names."""

import numpy as np
import pytest

from flexilc.experiment.experiment import Experiment
from flexilc.experiment.saved import find_runs
from flexilc.plots import trials as trial_plots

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

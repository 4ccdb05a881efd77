"""The figure writer: both files from one layout, equal to what matplotlib's own "tight" save gives."""

import io

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.image import imread

from flexilc.plots.common import STYLE, log_y, save


def _figure() -> plt.Figure:
    """A figure like the convergence figures: constrained layout, log axis, a legend outside the axes."""
    with plt.rc_context(STYLE):
        fig, axes = plt.subplots(1, 2, figsize=(6, 2.5), layout="constrained")
        k = np.arange(1, 31)
        for ax in axes:
            ax.semilogy(k, 0.24 * 0.8 ** k, marker="o", label="a long learner name, joint 1")
            ax.set_ylabel("max over t of |e_q| (rad)")
            log_y(ax)
        fig.suptitle("a title over both axes")
        fig.legend(loc="outside right upper")
    return fig


def test_save_writes_the_png_savefig_tight_writes_and_a_pdf_of_the_same_page(tmp_path):
    reference = _figure()
    png, pdf = io.BytesIO(), io.BytesIO()
    with plt.rc_context(STYLE):
        reference.savefig(png, format="png", bbox_inches="tight")
        reference.savefig(pdf, format="pdf", bbox_inches="tight")
    plt.close(reference)
    with plt.rc_context(STYLE):
        fig = _figure()
        names = save(fig, tmp_path, "fig")
    assert names == ["fig.png", "fig.pdf"]
    png.seek(0)
    expected, written = imread(png), imread(tmp_path / "fig.png")
    assert expected.shape == written.shape and np.array_equal(expected, written)
    media_box = [line for line in pdf.getvalue().split(b"\n") if b"/MediaBox" in line]
    assert media_box and media_box[0] in (tmp_path / "fig.pdf").read_bytes()
    assert not plt.fignum_exists(fig.number)  # closed after saving


def test_save_draws_the_figure_once_per_file(tmp_path):
    fig = _figure()
    draws = []
    draw = fig.draw
    fig.draw = lambda renderer: (draws.append(type(renderer).__name__), draw(renderer))
    with plt.rc_context({**STYLE, "figure.autolayout": True}):  # a user's matplotlibrc must not bring a layout back
        save(fig, tmp_path, "fig")
    assert len(draws) == 2, draws  # one per file: the layout runs alone; a placeholder engine left on the figure
    #                                 makes savefig draw each file twice


def test_a_figure_without_a_layout_engine_gets_the_tight_box_too(tmp_path):
    """No layout engine: save draws it once for its extents, and the PNG is matplotlib's own "tight" one."""
    def figure():
        with plt.rc_context(STYLE):
            fig, ax = plt.subplots(figsize=(4, 2.5))
            ax.plot([1, 2, 3], [3, 1, 2], label="a label")
            ax.set_ylabel("a label out to the left (rad)")
            fig.legend(loc="upper right")
        return fig
    reference, png = figure(), io.BytesIO()
    with plt.rc_context(STYLE):
        reference.savefig(png, format="png", bbox_inches="tight")
    plt.close(reference)
    with plt.rc_context(STYLE):
        save(figure(), tmp_path, "plain")
    png.seek(0)
    expected, written = imread(png), imread(tmp_path / "plain.png")
    assert expected.shape == written.shape and np.array_equal(expected, written)

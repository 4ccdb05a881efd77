"""Shared figure helpers: one style, trial and log axes that read at a glance, PNG and PDF side by side."""

from __future__ import annotations

import io
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.ticker import FuncFormatter, LogLocator, MaxNLocator

from flexilc.io.atomic import atomic_path

STYLE = {"figure.dpi": 110, "axes.grid": True, "grid.alpha": 0.3, "font.size": 9, "legend.fontsize": 8}
#: A log axis spanning at most this many decades gets labels at 2 and 5 times each power of ten too.
LABEL_SUBS_MAX_DECADES = 4.0


def trial_axis(ax: plt.Axes) -> None:
    """Label the x axis ``trial k`` with ticks at whole trials only."""
    ax.set_xlabel("trial k")
    ax.xaxis.set_major_locator(MaxNLocator(integer=True))


def log_y(ax: plt.Axes) -> None:
    """Label a log y axis (call after plotting) in plain numbers (0.002, 0.005, 0.01): when it spans
    at most :data:`LABEL_SUBS_MAX_DECADES` decades, every power of ten and 2× and 5× of each (under
    one decade, matplotlib's minor ticks 2×, 3×, … 9×); over that many, the powers of ten alone,
    as 10⁻ᵏ."""
    low, high = ax.get_ylim()
    decades = np.log10(high / low)
    ax.yaxis.set_major_locator(LogLocator(base=10, numticks=12))
    if decades > LABEL_SUBS_MAX_DECADES:
        return
    if decades >= 1.0:
        ax.yaxis.set_minor_locator(LogLocator(base=10, subs=(2.0, 5.0), numticks=12))
    plain = FuncFormatter(lambda y, _: f"{y:g}")
    ax.yaxis.set_major_formatter(plain)
    ax.yaxis.set_minor_formatter(plain)


def scenarios_text(scenarios) -> str:
    """``scenario nominal`` or ``scenarios disturbance, nominal``, for a title."""
    names = sorted({str(s) for s in scenarios})
    return f"scenario{'s' if len(names) > 1 else ''} {', '.join(names)}"


def save(fig: plt.Figure, out_dir: Path, stem: str) -> list[str]:
    """Write ``stem``.png and ``stem``.pdf into ``out_dir``; return the file names. Each is written
    whole or not at all; a failed write raises :class:`~flexilc.errors.OutputError` naming it."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    names = []
    # Lay the figure out once for both files: savefig(bbox_inches="tight") runs the constrained layout in a
    # measuring draw of its own before each file's real draw; the box given instead is "tight"'s, the extent of
    # the content padded by savefig.pad_inches (the same PNG, pixel for pixel, and the same PDF page). The layout
    # engine runs alone, not in a draw of every artist (which adds nothing the box needs: an eighth of the CPU of
    # reproduce's figures); a figure without one is drawn once for its text's extents. The engine is then
    # removed, not set to "none" (a placeholder engine, for which savefig draws each file twice), with the rc
    # settings that would bring one back off (savefig restores the engine after each file).
    engine = fig.get_layout_engine()
    if engine is None:
        fig.draw_without_rendering()
    else:
        engine.execute(fig)
    bbox = fig.get_tightbbox().padded(plt.rcParams["savefig.pad_inches"])
    with plt.rc_context({"figure.autolayout": False, "figure.constrained_layout.use": False}):
        fig.set_layout_engine(None)
        for ext in ("png", "pdf"):
            image = io.BytesIO()  # in memory: matplotlib's PDF writer hides a failed write behind an AttributeError
            fig.savefig(image, format=ext, bbox_inches=bbox)
            with atomic_path(out_dir / f"{stem}.{ext}") as tmp:
                tmp.write_bytes(image.getvalue())
            names.append(f"{stem}.{ext}")
    plt.close(fig)
    return names

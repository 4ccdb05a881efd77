"""Shared figure helpers: one style, PNG and PDF side by side."""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt

STYLE = {"figure.dpi": 110, "axes.grid": True, "grid.alpha": 0.3, "font.size": 9, "legend.fontsize": 8}


def save(fig: plt.Figure, out_dir: Path, stem: str) -> list[str]:
    """Write ``stem``.png and ``stem``.pdf into ``out_dir``; return the file names."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    names = []
    for ext in ("png", "pdf"):
        fig.savefig(out_dir / f"{stem}.{ext}", bbox_inches="tight")
        names.append(f"{stem}.{ext}")
    plt.close(fig)
    return names

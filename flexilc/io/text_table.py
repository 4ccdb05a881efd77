"""Plain-text tables with aligned columns, for terminal output and monospace text views."""

from __future__ import annotations

from collections.abc import Iterable, Sequence


def aligned(rows: Sequence[Sequence[object]], right: Iterable[int] = ()) -> list[str]:
    """One line per row, each column padded to its widest cell and two spaces apart.

    Parameters
    ----------
    rows : sequence of sequences
        The cells, header row first; every row has the same number of cells (``str`` is applied).
    right : iterable of int
        Indices of the columns aligned right (numbers); the others are aligned left.

    Returns
    -------
    list of str
        The lines, without trailing spaces.
    """
    cells = [[str(c) for c in row] for row in rows]
    widths = [max(len(row[i]) for row in cells) for i in range(len(cells[0]))]
    right = set(right)
    return ["  ".join(c.rjust(w) if i in right else c.ljust(w) for i, (c, w) in enumerate(zip(row, widths, strict=True)))
            .rstrip() for row in cells]

"""Write a file under a temporary name and rename it into place, so no reader sees half a file."""

from __future__ import annotations

import os
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

PARTIAL_SUFFIX = ".partial"


class AtomicFile:
    """A file written at ``tmp`` (``.<name>.partial`` beside ``path``) and renamed to ``path`` by
    :meth:`commit` (``os.replace``); :meth:`discard` removes it. A process killed in between leaves
    only the ``.partial`` file, which no reader takes for the output."""

    def __init__(self, path: str | Path):
        self.path = Path(path)
        self.tmp = self.path.with_name(f".{self.path.name}{PARTIAL_SUFFIX}")

    def commit(self) -> Path:
        os.replace(self.tmp, self.path)
        return self.path

    def discard(self) -> None:
        self.tmp.unlink(missing_ok=True)


@contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """Yield the temporary path of an :class:`AtomicFile`; commit on success, discard on failure."""
    target = AtomicFile(path)
    try:
        yield target.tmp
        target.commit()
    finally:
        target.discard()

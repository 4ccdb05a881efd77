"""Write a file under a temporary name and rename it into place, so no reader sees half a file;
a write that fails is one :class:`~flexilc.errors.OutputError` naming the file and the OS's reason."""

from __future__ import annotations

import os
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from flexilc.errors import OutputError

PARTIAL_SUFFIX = ".partial"
#: Bytes :func:`refusal` appends: more than the last block of a full disk or a file-size limit takes.
PROBE_BYTES = 1 << 20


def os_reason(exc: OSError) -> str:
    """The operating system's words for ``exc`` (``No space left on device``), without a library's
    wrapping (pyarrow's ``Error writing bytes to file. Detail: [errno 28] …``)."""
    return os.strerror(exc.errno) if exc.errno else exc.strerror or str(exc)


@contextmanager
def writing(path: str | Path) -> Iterator[None]:
    """Raise an OSError met inside (the write of ``path``) as an OutputError naming ``path``."""
    try:
        yield
    except OutputError:
        raise
    except OSError as exc:
        raise OutputError(path, os_reason(exc)) from exc


def refusal(path: str | Path) -> str | None:
    """Why the OS refuses to append :data:`PROBE_BYTES` to ``path`` (``No space left on device``,
    ``File too large``), or None if it takes them.

    For a writer that reports no reason (Rerun's file writer logs it from its own thread and
    stops); ``path`` is the partial file of that writer, which is discarded next.
    """
    try:
        with open(path, "ab") as f:
            f.write(bytes(PROBE_BYTES))
            f.flush()
            os.fsync(f.fileno())
    except OSError as exc:
        return os_reason(exc)
    return None


class AtomicFile:
    """A file written at ``tmp`` (``.<name>.partial`` beside ``path``) and renamed to ``path`` by
    :meth:`commit` (``os.replace``); :meth:`discard` removes it. A process killed in between leaves
    only the ``.partial`` file, which no reader takes for the output."""

    def __init__(self, path: str | Path):
        self.path = Path(path)
        self.tmp = self.path.with_name(f".{self.path.name}{PARTIAL_SUFFIX}")

    def commit(self) -> Path:
        with writing(self.path):
            os.replace(self.tmp, self.path)
        return self.path

    def discard(self) -> None:
        self.tmp.unlink(missing_ok=True)


@contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """Yield the temporary path of an :class:`AtomicFile`; commit on success, discard on failure.
    An OSError inside is raised as an OutputError naming ``path`` (see :func:`writing`)."""
    target = AtomicFile(path)
    try:
        with writing(target.path):
            yield target.tmp
        target.commit()
    finally:
        target.discard()

"""Write a file under a temporary name and rename it into place, so no reader sees half a file;
a write that fails is one :class:`~flexilc.errors.OutputError` naming the file and the OS's reason."""

from __future__ import annotations

import os
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from flexilc.errors import OutputError

PARTIAL_SUFFIX = ".partial"
#: Bytes :class:`PipedFile` copies at a time.
COPY_BYTES = 1 << 20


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


class PipedFile(AtomicFile):
    """An :class:`AtomicFile` that another writer fills through a pipe (:attr:`source`, a path such
    as ``/dev/fd/7``), copied into :attr:`tmp` by a thread of ours, so a failed write is ours to see.

    For a library that writes from its own thread and reports no reason (Rerun 0.41's file sink
    logs it, stops, and a flush queued behind the failure waits forever). A failed write is kept
    and the rest of the stream read and dropped, so the writer never blocks; :meth:`check` and
    :meth:`commit` raise it as an :class:`~flexilc.errors.OutputError` naming :attr:`path`.
    Call :meth:`opened` once the writer has opened :attr:`source`; :meth:`commit` and
    :meth:`discard` wait for the writer to close it.
    """

    def __init__(self, path: str | Path):
        super().__init__(path)
        read_fd, self._write_fd = os.pipe()
        self.source = f"/dev/fd/{self._write_fd}"
        self.error: OutputError | None = None
        self._copier = threading.Thread(target=self._copy, args=(read_fd,), name=f"copy to {self.tmp}", daemon=True)
        self._copier.start()

    def _copy(self, read_fd: int) -> None:
        with open(read_fd, "rb") as pipe:
            try:
                with open(self.tmp, "wb") as out:
                    while chunk := pipe.read1(COPY_BYTES):
                        out.write(chunk)
                        out.flush()  # a failed write is seen at its chunk
            except OSError as exc:
                self.error = OutputError(self.path, os_reason(exc))
                while pipe.read1(COPY_BYTES):
                    pass

    def opened(self) -> None:
        """The writer holds :attr:`source` open now: our end closes, so its close ends the copy."""
        if self._write_fd is not None:
            os.close(self._write_fd)
            self._write_fd = None

    def check(self) -> None:
        """Raise the OutputError of a failed write, if one failed so far."""
        if self.error is not None:
            raise self.error

    def commit(self) -> Path:
        self.opened()
        self._copier.join()
        self.check()
        return super().commit()

    def discard(self) -> None:
        self.opened()
        self._copier.join()
        super().discard()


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

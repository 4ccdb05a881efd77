"""run.json's writes counted, through the one function that writes it."""

import errno
import os

from flexilc.errors import OutputError
from flexilc.experiment import record


def run_json_writes(monkeypatch, fail_at: int | None = None) -> list[dict]:
    """Route every write of run.json (:func:`flexilc.experiment.record.write_run_info`) through a
    counter; returns the list the records written are appended to, in order. With ``fail_at`` = k,
    the k-th write (1-based) is appended, then fails as on a full disk, writing nothing."""
    written: list[dict] = []
    write = record.write_run_info

    def counted(out_dir, info):
        written.append(dict(info))
        if len(written) == fail_at:
            raise OutputError(out_dir / record.RUN_FILE, os.strerror(errno.ENOSPC))
        return write(out_dir, info)

    monkeypatch.setattr(record, "write_run_info", counted)
    return written

"""The columns of every file flexilc reads back, declared once, and the one check of them.

Each :class:`FileKind` lists a file's columns with the Arrow type its writer gives them and
their unit (field metadata ``unit``, kept in the written file). The run writers cast their
tables to these schemas (:mod:`flexilc.io.parquet`), so writer and reader cannot drift; a
collected sweep's copy of a run file is declared from the run's (:func:`collected`).

:func:`check_columns` is the one check: given a Parquet footer (``pyarrow.parquet.read_schema``
reads a few kB whatever the file's size) or a CSV header, it names the first missing or
mistyped column in one line (:class:`DamagedFileError`, exit status 2). :func:`read_table`
reads a Parquet file after it; a CSV file has no types, so its reader checks its values cell
by cell.

A reader accepts what pandas, polars or DuckDB write for the same data: an integer of any
width, a float of any width (or an integer) where a float is declared, text plain or
dictionary-encoded; it keeps columns it does not know (a collected sweep's swept keys).
"""

from __future__ import annotations

import difflib
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

import pyarrow as pa
import pyarrow.parquet as pq

from flexilc.errors import ConfigError
from flexilc.run.history import SIGNALS

#: Units of the error signals of :data:`flexilc.run.history.SIGNALS`.
SIGNAL_UNITS = {"e_q": "rad", "e_dq": "rad/s", "e_ddq": "rad/s²"}
_TEXT = pa.dictionary(pa.int32(), pa.string())


def column(name: str, type_: pa.DataType, unit: str | None = None) -> pa.Field:
    """A declared column: ``name``, the type its writer gives it, and its unit (SI) when it has one."""
    return pa.field(name, type_, metadata={"unit": unit} if unit else None)


def unit_of(field: pa.Field) -> str | None:
    """The unit a declared column carries (field metadata ``unit``), or None."""
    return (field.metadata or {}).get(b"unit", b"").decode() or None


@dataclass(frozen=True)
class FileKind:
    """The columns of one kind of file.

    Attributes
    ----------
    what : str
        What the file is, for messages (``a run's error history``).
    schema : pyarrow.Schema
        Every column the writer writes, in its order, with type and unit.
    keys : tuple of str
        The columns among them that say which run (or job) a row belongs to.
    optional : pyarrow.Schema
        Columns a reader uses when present (a measured trial's ``dq``); checked only then.
    added : tuple of str
        Columns of ``schema`` that files written before them lack (the commanded torque ``u`` of
        errors.parquet): the writer writes them, a reader checks them only when present.
    """

    what: str
    schema: pa.Schema
    keys: tuple[str, ...] = ()
    optional: pa.Schema = pa.schema([])
    added: tuple[str, ...] = ()


class DamagedFileError(ConfigError):
    """A file flexilc reads back lacks a column or holds one of the wrong type (exit status 2).

    ``problem`` is the message without the path (a run's skip reason names the file alone).
    """

    def __init__(self, path: Path, problem: str):
        self.path, self.problem = Path(path), problem
        super().__init__(f"{path}: {problem}")


RUN_KEYS = (column("learner", _TEXT), column("scenario", _TEXT), column("seed", pa.int64()))

ERRORS = FileKind(
    "a run's error history",
    pa.schema([column("trial", pa.int32()), column("k", pa.int32()), column("t", pa.float64(), "s"),
               column("joint", pa.int8()),
               *(column(s, pa.float64(), SIGNAL_UNITS[s]) for s in SIGNALS),
               column("v", pa.float64(), "N·m"), column("u", pa.float64(), "N·m"), *RUN_KEYS]),
    keys=tuple(f.name for f in RUN_KEYS), added=("u",))

#: The summary's torque columns (:mod:`flexilc.io.parquet`): the peak commanded |u|, the limit, the saturated fraction.
TORQUE_COLUMNS = ("max_abs_u", "u_max", "sat_frac")

SUMMARY = FileKind(
    "a run's summary",
    pa.schema([column("trial", pa.int32()), column("joint", pa.int8()),
               *(column(f"{stat}_{s}", pa.float64(), SIGNAL_UNITS[s]) for s in SIGNALS for stat in ("max_abs", "rms")),
               column("max_abs_u", pa.float64(), "N·m"), column("u_max", pa.float64(), "N·m"),
               column("sat_frac", pa.float64(), "1"), *RUN_KEYS]),
    keys=ERRORS.keys, added=TORQUE_COLUMNS)

#: The columns a collected sweep adds to each row of a job (flexilc.apps.collect), before the swept ones.
JOB_COLUMNS = (column("job", pa.int64()), column("status", pa.string()), column("reason", pa.string()))

#: The jobs table of a collected sweep (:mod:`flexilc.apps.collect`), declared by :data:`JOBS`; its folder is not a run.
JOBS_FILE = "jobs.parquet"
JOBS = FileKind(
    "a collected sweep's jobs table",
    pa.schema([*JOB_COLUMNS, column("dir", pa.string()), column("trials_completed", pa.int64()),
               column("wall_time_s", pa.float64(), "s"), column("final_max_abs_e_q", pa.float64(), "rad"),
               column("learner", pa.string()), column("scenario", pa.string()), column("seed", pa.int64())]),
    keys=("job", *ERRORS.keys))


def collected(kind: FileKind) -> FileKind:
    """A run file as ``flexilc collect`` merges it: run keys as plain text, then the job's columns."""
    fields = [column(f.name, f.type.value_type, unit_of(f)) if pa.types.is_dictionary(f.type) else f
              for f in kind.schema]
    return FileKind(f"{kind.what} in a collected sweep", pa.schema([*fields, *JOB_COLUMNS]), keys=JOBS.keys,
                    added=kind.added)


COLLECTED_SUMMARY = collected(SUMMARY)

MEASURED = FileKind(
    "a measured trial",
    pa.schema([column("t", pa.float64(), "s"), column("joint", pa.int64()), column("q", pa.float64(), "rad"),
               column("v", pa.float64(), "N·m")]),
    optional=pa.schema([column("dq", pa.float64(), "rad/s"), column("ddq", pa.float64(), "rad/s²"),
                        column("u", pa.float64(), "N·m")]))


def _family(type_: pa.DataType) -> str:
    if pa.types.is_dictionary(type_):
        type_ = type_.value_type
    if pa.types.is_integer(type_):
        return "an integer"
    if pa.types.is_floating(type_):
        return "a number"
    if pa.types.is_string(type_) or pa.types.is_large_string(type_):
        return "text"
    return str(type_)


def _accepts(declared: pa.DataType, found: pa.DataType) -> bool:
    want, got = _family(declared), _family(found)
    return got == want or (want == "a number" and got == "an integer")


def _lookalike(name: str, unknown: list[str]) -> str | None:
    """The unknown column that looks most like a renamed ``name`` (``e_q_rad``, ``eq``), or None."""
    renamed = [c for c in unknown if c.startswith(name) and not c[len(name):len(name) + 1].isalnum()]
    return (renamed or difflib.get_close_matches(name, unknown, n=1, cutoff=0.6) or [None])[0]


def check_columns(path: Path, kind: FileKind, found: pa.Schema | Iterable[str]) -> None:
    """Refuse a file whose columns ``found`` (a Parquet footer's schema, or the names of a CSV
    header, which carry no types) lack a column of ``kind`` or hold one of another type.

    Raises
    ------
    DamagedFileError
        Naming the first such column, in the declared order.
    """
    types = dict(zip(found.names, found.types, strict=True)) if isinstance(found, pa.Schema) else {}
    names = list(found.names) if isinstance(found, pa.Schema) else [str(c) for c in found]
    known = kind.schema.names + kind.optional.names
    for field in [*(f for f in kind.schema if f.name not in kind.added or f.name in names),
                  *(f for f in kind.optional if f.name in names)]:
        unit = f" ({unit_of(field)})" if unit_of(field) else ""
        what = f"{'run key' if field.name in kind.keys else 'column'} {field.name!r}"
        if field.name not in names:
            like = _lookalike(field.name, [c for c in names if c not in known])
            found_instead = f", found {like!r} instead" if like else ""
            raise DamagedFileError(path, f"{what} is missing{found_instead} ({kind.what} has "
                                         f"{', '.join(kind.schema.names)})")
        if field.name in types and not _accepts(field.type, types[field.name]):
            raise DamagedFileError(path, f"{what} is {types[field.name]}, {kind.what} needs "
                                         f"{_family(field.type)}{unit}")


def read_table(path: Path, kind: FileKind, columns: Sequence[str] | None = None) -> pa.Table:
    """The Parquet file at ``path`` (only its ``columns``, None: all), read after :func:`check_columns` on its
    footer (every column ``kind`` declares is checked, whichever are read).

    Raises
    ------
    DamagedFileError
        A column of ``kind`` is missing or of another type.
    OSError, pyarrow.ArrowException
        The file is missing or not Parquet (each caller words that: a run is skipped, a measured
        log refused).
    """
    with pq.ParquetFile(path) as file:  # the footer is read once, for the check and the read
        check_columns(path, kind, file.schema_arrow)
        return file.read(columns=None if columns is None else list(columns))

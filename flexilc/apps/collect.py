"""``flexilc collect``: every job of a sweep in one Parquet dataset.

A sweep directory (``flexilc run -m``) holds ``multirun.yaml`` and one folder per job with
``.hydra/`` and, once the job started, ``run.json``. :func:`collect` writes ``collected/``:

``jobs.parquet``
    One row per job of the sweep, started or not: ``job`` (Hydra's job number), ``status``
    (``complete``, ``diverged``, ``failed``, ``interrupted``, ``running`` — still running or
    killed —, ``unreadable`` — complete, but a file is missing or damaged —, ``not started``),
    ``reason`` (why a job is not complete, else empty), ``dir``, ``trials_completed``,
    ``wall_time_s``, ``final_max_abs_e_q`` (worst joint, last finished trial, rad), the run keys
    ``learner``, ``scenario``, ``seed`` and one column per swept override, named by its key
    (``learner.B``, ``sim.dt``, …; a swept ``learner``, ``scenario`` or ``seed`` is the run key's
    column).
``summary.parquet``
    Every readable job's summary rows (trial, joint, ``max_abs_*``, ``rms_*``) with ``job``,
    ``status``, ``reason`` and the swept columns.
``errors.parquet`` (``--histories``)
    The same for the jobs' errors.parquet (as many trials as each job kept, see ``output.histories``).
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

import pyarrow as pa
import pyarrow.parquet as pq
from omegaconf import OmegaConf

from flexilc.errors import ConfigError
from flexilc.experiment.record import RUN_FILE, read_run_info
from flexilc.experiment.saved import KINDS, check_run
from flexilc.io.atomic import atomic_path
from flexilc.io.parquet import ERRORS_FILE, SUMMARY_FILE
from flexilc.io.schema import JOBS_FILE, read_table
from flexilc.io.text_table import aligned
from flexilc.run.outcome import COMPLETE, RUNNING, status_reason

OUT_DIR = "collected"
RUN_KEYS = ("learner", "scenario", "seed")
#: A job's status when no run.json says otherwise (the run statuses are flexilc.run.outcome's).
NOT_STARTED = "not started"
#: A job whose run.json says complete although one of its files is missing or damaged.
UNREADABLE = "unreadable"


@dataclass
class Job:
    """One job of a sweep as found on disk (or only planned, when it never started)."""
    num: int | None
    overrides: list[str]
    path: Path | None = None
    info: dict = field(default_factory=dict)
    status: str = NOT_STARTED
    reason: str = ""
    readable: bool = False


def _parse(overrides: list[str]):
    from hydra.core.override_parser.overrides_parser import OverridesParser

    return OverridesParser.create().parse_overrides(list(overrides))


def planned_jobs(sweep_dir: Path) -> tuple[list[list[str]] | None, list[str]]:
    """The jobs a sweep lays out, in Hydra's job order, and the swept keys, from multirun.yaml.

    (None, []) when there is no multirun.yaml or its sweep is not a grid (another sweeper's).
    """
    path = Path(sweep_dir) / "multirun.yaml"
    if not path.exists():
        return None, []
    from hydra._internal.core_plugins.basic_sweeper import BasicSweeper
    from hydra.errors import HydraException

    task = list(OmegaConf.load(path).hydra.overrides.task)
    try:
        parsed = _parse(task)
        jobs = BasicSweeper.split_arguments(parsed, None)[0]
    except HydraException:
        return None, []
    return [list(j) for j in jobs], [o.get_key_element() for o in parsed if o.is_sweep_override()]


def _job_dirs(sweep_dir: Path) -> list[Path]:
    return sorted(p for p in Path(sweep_dir).iterdir()
                  if p.is_dir() and ((p / RUN_FILE).exists() or (p / ".hydra" / "overrides.yaml").exists()))


def scan_jobs(sweep_dir: Path) -> tuple[list[Job], list[str]]:
    """Every job of the sweep at ``sweep_dir`` with its status and reason, and the swept keys."""
    sweep_dir = Path(sweep_dir)
    if not sweep_dir.is_dir():
        raise ConfigError(f"no such directory: {sweep_dir}")
    planned, swept = planned_jobs(sweep_dir)
    found = []
    for d in _job_dirs(sweep_dir):
        run, why = check_run(d)
        info = run.info if run is not None else _read_info(d)
        job_info = info.get("job") or {}
        overrides = job_info.get("overrides")
        saved = d / ".hydra" / "overrides.yaml"
        if overrides is None:
            overrides = list(OmegaConf.load(saved)) if saved.exists() else []
        status = info.get("status", RUNNING)
        why = _reason(d, info, why if run is None else "")
        if run is None and status == COMPLETE:  # run.json says so, but a file is missing or unreadable
            status = UNREADABLE
        found.append(Job(num=job_info.get("num"), overrides=[str(o) for o in overrides], path=d, info=info,
                         status=status, reason=why, readable=run is not None))
    if planned is None:
        if not found:
            raise ConfigError(f"{sweep_dir} is not a sweep directory: no multirun.yaml and no job folder")
        swept = _varying_keys(found)
        return sorted(found, key=lambda j: (j.num is None, j.num or 0, str(j.path))), swept
    by_overrides = {tuple(j.overrides): j for j in found}
    jobs = []
    for num, overrides in enumerate(planned):
        job = by_overrides.pop(tuple(overrides), None) or Job(num=num, overrides=overrides,
                                                               reason="the sweep ended before this job started")
        job.num = num
        jobs.append(job)
    jobs += sorted(by_overrides.values(), key=lambda j: str(j.path))  # folders the plan does not name
    return jobs, swept


def _reason(d: Path, info: dict, unreadable: str) -> str:
    """Why a job is not complete, in its run.json's words (:func:`~flexilc.run.outcome.status_reason`);
    for a complete one, why a file is ``unreadable`` ("" if none is)."""
    if not (d / RUN_FILE).exists():
        return "no run.json: killed before the job started, or still starting"
    return status_reason({"status": RUNNING, **info}) or unreadable


def _read_info(d: Path) -> dict:
    """run.json of a job that :func:`check_run` did not take, or {} when it is missing or unreadable."""
    try:
        return read_run_info(d)
    except (OSError, ValueError):
        return {}


def _varying_keys(jobs: list[Job]) -> list[str]:
    values: dict[str, set] = {}
    for job in jobs:
        for o in job.overrides:
            key, _, value = o.partition("=")
            values.setdefault(key, set()).add(value)
    return [k for k, v in values.items() if len(v) > 1]


def _override_values(job: Job) -> dict:
    return {o.get_key_element(): o.value() for o in _parse(job.overrides)} if job.overrides else {}


def _column(values: list) -> pa.Array:
    """A typed column: integers, floats or booleans when every known value is one, else strings."""
    known = [v for v in values if v is not None]
    if known and all(isinstance(v, bool) for v in known):
        return pa.array(values, pa.bool_())
    if known and all(isinstance(v, int) and not isinstance(v, bool) for v in known):
        return pa.array(values, pa.int64())
    if known and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in known):
        return pa.array([None if v is None else float(v) for v in values], pa.float64())
    return pa.array([None if v is None else str(v) for v in values], pa.string())


def jobs_table(jobs: list[Job], swept: list[str]) -> pa.Table:
    """The jobs.parquet table (see module docstring)."""
    values = [_override_values(j) for j in jobs]
    columns = {
        "job": pa.array([j.num for j in jobs], pa.int64()),
        "status": pa.array([j.status for j in jobs], pa.string()),
        "reason": pa.array([j.reason for j in jobs], pa.string()),
        "dir": pa.array([j.path.name if j.path else None for j in jobs], pa.string()),
        "trials_completed": pa.array([j.info.get("trials_completed") for j in jobs], pa.int64()),
        "wall_time_s": pa.array([j.info.get("wall_time_s") for j in jobs], pa.float64()),
        "final_max_abs_e_q": pa.array([max(j.info["max_abs_e_q_last"]) if j.info.get("max_abs_e_q_last") else None
                                       for j in jobs], pa.float64()),
    }
    for key in RUN_KEYS:
        columns[key] = _column([j.info.get(key, v.get(key)) for j, v in zip(jobs, values, strict=True)])
    for key in swept:
        if key not in columns:
            columns[key] = _column([v.get(key) for v in values])
    return pa.table(columns)


def _stream(jobs: list[Job], jobs_tab: pa.Table, name: str, out: Path) -> int:
    """Concatenate each readable job's ``name`` Parquet file with its jobs.parquet columns into ``out``,
    one row group per job; returns the number of rows written."""
    per_job = [c for c in jobs_tab.column_names if c not in ("dir", "trials_completed", "wall_time_s",
                                                              "final_max_abs_e_q", *RUN_KEYS)]
    writer, rows = None, 0
    with atomic_path(out) as tmp:
        for i, job in enumerate(jobs):
            if not job.readable or not (job.path / name).exists():
                continue
            table = read_table(job.path / name, KINDS[name])
            table = table.cast(pa.schema([pa.field(f.name, pa.string()) if pa.types.is_dictionary(f.type) else f
                                          for f in table.schema]))
            for col in per_job:
                if col not in table.column_names:
                    value = jobs_tab.column(col)[i]
                    table = table.append_column(col, pa.array([value.as_py()] * len(table), value.type))
            if writer is None:
                writer = pq.ParquetWriter(tmp, table.schema, compression="zstd")
            writer.write_table(table.select(writer.schema.names))
            rows += len(table)
        if writer is None:
            raise ConfigError(f"no job of the sweep has a readable {name}")
        writer.close()
    return rows


@dataclass
class Collected:
    """What :func:`collect` wrote."""
    out_dir: Path
    jobs: list[Job]
    swept: list[str]
    files: dict[str, int]  # file name -> rows
    figures: list[str] = field(default_factory=list)
    recording: Path | None = None  # sweep.rrd (flexilc.io.sweep_recording), when a job was readable


def collect(sweep_dir: Path, histories: bool = False, out_dir: Path | None = None, figures: bool = True) -> Collected:
    """Merge the sweep at ``sweep_dir`` into ``out_dir`` (default ``<sweep_dir>/collected``)."""
    jobs, swept = scan_jobs(sweep_dir)
    out = Path(out_dir) if out_dir else Path(sweep_dir) / OUT_DIR
    out.mkdir(parents=True, exist_ok=True)
    table = jobs_table(jobs, swept)
    with atomic_path(out / JOBS_FILE) as tmp:
        pq.write_table(table, tmp, compression="zstd")
    files = {JOBS_FILE: len(table)}
    if any(j.readable for j in jobs):
        files[SUMMARY_FILE] = _stream(jobs, table, SUMMARY_FILE, out / SUMMARY_FILE)
        if histories:
            files[ERRORS_FILE] = _stream(jobs, table, ERRORS_FILE, out / ERRORS_FILE)
    result = Collected(out_dir=out, jobs=jobs, swept=swept, files=files)
    if SUMMARY_FILE in files:
        from flexilc.io.sweep_recording import SWEEP_RRD, write_sweep_recording

        summary = pq.read_table(out / SUMMARY_FILE, columns=["job", "trial", "joint", "max_abs_e_q", "rms_e_q"])
        result.recording = write_sweep_recording(
            out / SWEEP_RRD, table.to_pandas(), summary.to_pandas(), swept,
            f"sweep {Path(sweep_dir).resolve().name}: {len(jobs)} jobs ({status_counts(jobs)})")
    if figures and SUMMARY_FILE in files:
        from flexilc.plots.sweep import render_sweep

        result.figures = render_sweep(out / JOBS_FILE, out / SUMMARY_FILE, swept, out / "figures")
    return result


def status_counts(jobs: list[Job]) -> str:
    """``127 complete, 1 diverged`` (complete first, then the others by count)."""
    counts = Counter(j.status for j in jobs)
    order = sorted(counts, key=lambda s: (s != COMPLETE, -counts[s], s))
    return ", ".join(f"{counts[s]} {s}" for s in order)


def final_error_lines(jobs: list[Job], swept: list[str]) -> list[str]:
    """The table ``flexilc collect`` prints: per value of each swept key, the median and the range of
    ``final_max_abs_e_q`` (worst joint, last trial, rad) over the complete jobs with that value (that
    is, over the other keys), and how many of its jobs did not complete. Nothing when no key is swept.

    Parameters
    ----------
    jobs : list of Job
        The sweep's jobs (:func:`scan_jobs`), as in jobs.parquet (:func:`jobs_table`).
    swept : list of str
        The swept keys.
    """
    if not swept:
        return []
    df = jobs_table(jobs, swept).to_pandas()
    rows = []
    for key in swept:
        for value, group in df.groupby(key, sort=True, dropna=False):
            done = group[(group.status == COMPLETE) & group.final_max_abs_e_q.notna()].final_max_abs_e_q
            other = len(group) - len(done)
            median = f"{done.median():.4g}" if len(done) else "-"
            spread = f"{done.min():.4g} – {done.max():.4g}" if len(done) > 1 else ""
            rows.append((f"{key}={value}", str(len(done)), median, spread, f"{other} not complete" if other else ""))
    return ["final max|e_q| (rad, worst joint, last trial) of the complete jobs: median and range over the "
            "other keys", *aligned([("swept value", "jobs", "median", "range", ""), *rows], right=(1, 2))]


def incomplete_line(job: Job) -> str:
    """``flexilc: job 3 failed: <reason> (<dir>)`` for a job that is not complete."""
    where = job.path if job.path is not None else " ".join(job.overrides)
    return f"flexilc: job {job.num} {job.status}: {job.reason} ({where})"


def sweep_report(sweep_dir: Path, shown: int = 10) -> list[str]:
    """How the jobs of a sweep ended: one line per job that did not complete (at most ``shown``),
    then the counts (printed by the sweeper at the end); nothing when no job started."""
    try:
        jobs, _ = scan_jobs(sweep_dir)
    except (ConfigError, OSError) as exc:
        return [f"flexilc: sweep {sweep_dir}: {exc}"]
    if all(j.path is None for j in jobs):
        return []  # no job started (the check before the launch failed): nothing to report
    lines = [incomplete_line(j) for j in jobs if j.status != COMPLETE]
    if len(lines) > shown:
        lines = [*lines[:shown], f"flexilc: … and {len(lines) - shown} more jobs not complete"]
    return [*lines, f"flexilc: sweep {sweep_dir}: {len(jobs)} jobs: {status_counts(jobs)}; "
                    f"`flexilc collect {sweep_dir}` merges them"]

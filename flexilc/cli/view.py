"""``flexilc view``: open one or many runs' recordings in the Rerun viewer.

Each run's ``run.rrd`` has its own recording id, so a sweep opens as one recording per job in
one viewer (the left panel lists them when several are open; each names its run above its views).
A collected sweep (``flexilc collect``) opens with its ``collected/sweep.rrd`` first: every job's
error per trial on one view, and what ``--screenshot`` renders of the sweep.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pyarrow.parquet as pq

from flexilc.apps.collect import OUT_DIR
from flexilc.errors import ConfigError
from flexilc.experiment.record import RUN_FILE
from flexilc.experiment.saved import check_run
from flexilc.io import sweep_recording, webview
from flexilc.io.parquet import SUMMARY_FILE
from flexilc.io.rerun_log import APPLICATION_ID, RRD_FILE, TABS, blueprint, check_tab
from flexilc.io.schema import JOBS_FILE
from flexilc.io.sweep_recording import SWEEP_RRD

WEB_PORT, GRPC_PORT = 9090, 9876


def recordings(paths: list[Path]) -> list[Path]:
    """The .rrd files named by ``paths``: files as given, directories searched for run.rrd (a
    collected sweep's ``collected/sweep.rrd`` before its jobs' recordings; a learn-step state's, made
    from its measured trials when it is missing or older than the state's last step)."""
    found: list[Path] = []
    made: list[Path] = []  # written whole by flexilc just now or after the state's last step: nothing to verify
    for path in paths:
        if path.is_dir() and (path / "session.json").is_file():  # apps.learn_step.SESSION_FILE
            from flexilc.apps.learn_step import state_recording  # the Experiment, numba: only for a state

            made.append(state_recording(path))
            found.append(made[-1])
        elif path.is_file():
            if path.suffix != ".rrd":
                raise ConfigError(f"not a Rerun recording (.rrd): {path}")
            found.append(path)
        elif path.is_dir():
            sweep = [path / OUT_DIR / SWEEP_RRD] if (path / OUT_DIR / SWEEP_RRD).exists() else []
            inside = [path / RRD_FILE] if (path / RRD_FILE).exists() else [*sweep, *sorted(path.rglob(RRD_FILE))]
            if not inside:
                raise ConfigError(f"no Rerun recording (run.rrd) at or below {path} "
                                  "(were the runs made with output.rerun=false?)")
            found += inside
        else:
            raise ConfigError(f"no such file or directory: {path}")
    for rrd in found:
        if rrd not in made:
            check_recording(rrd)
    return found


def check_recording(rrd: Path) -> None:
    """Refuse a recording whose run is not complete (run.json beside it) or whose file is cut short
    (``rerun rrd verify`` finds no footer), before any viewer opens."""
    if (rrd.parent / RUN_FILE).exists():
        run, why = check_run(rrd.parent)
        if run is None:
            raise ConfigError(f"{rrd}: its run is not complete: {why}")
        if run.info.get("rrd_footer") is False:  # a long run streamed without footer; run.json vouches for it
            return
    verify = [*webview.rerun_command(), "rrd", "verify", str(rrd)]
    try:
        res = subprocess.run(verify, capture_output=True, text=True, timeout=120)
    except (OSError, subprocess.TimeoutExpired):
        return  # no verifier here: the viewer will report what it cannot read
    if res.returncode != 0:
        detail = next((line.strip() for line in res.stdout.splitlines() + res.stderr.splitlines()
                       if line.strip() and not line.startswith("Error")), "verification failed")
        detail = detail.replace(f'"{rrd}"', "").replace(str(rrd), "").strip(' :"')
        raise ConfigError(f"{rrd}: not a complete Rerun recording ({detail})")


def view_blueprints(rrds: list[Path], tab: str, out_dir: Path) -> list[Path]:
    """Blueprint files (.rbl, in ``out_dir``) to open after ``rrds`` where their default blueprints are
    not what is asked: the runs' tab ``tab``, and, with several recordings, the left panel open on
    the list of recordings (a run's and a sweep's blueprint each, as they are separate applications)."""
    runs = [r for r in rrds if r.name != SWEEP_RRD]
    several = len(rrds) > 1
    files = []
    if runs and (tab != TABS[0] or several):
        shapes = []
        for rrd in runs:
            summary = rrd.parent / SUMMARY_FILE
            if not summary.exists():
                raise ConfigError(f"the viewer's layout needs the run's {SUMMARY_FILE} beside {rrd}")
            table = pq.read_table(summary, columns=["trial", "joint"])
            shapes.append((max(table.column("joint").to_pylist()), max(table.column("trial").to_pylist())))
        files.append(out_dir / f"{tab}.rbl")
        blueprint(max(s[0] for s in shapes), max(s[1] for s in shapes), tab=tab, sources=several).save(
            APPLICATION_ID, files[-1])
    if several and len(runs) < len(rrds):
        jobs = [pq.read_metadata(r.parent / JOBS_FILE).num_rows for r in rrds if r.name == SWEEP_RRD
                and (r.parent / JOBS_FILE).exists()]
        files.append(out_dir / "sweep.rbl")
        sweep_recording.blueprint(max(jobs, default=0), sources=True).save(sweep_recording.APPLICATION_ID, files[-1])
    return files


def shoot(rrds: list[Path], png: Path, tab: str) -> None:
    """Render the first of ``rrds`` (a collected sweep's comparison, when it is among them; the first
    run's recording for a ``tab`` other than the first) in the web viewer to ``png``, with a progress
    line on stderr at each stage. One recording only: the viewer shows one at a time, and which of
    several it shows first is its choice."""
    runs = [r for r in rrds if r.name != SWEEP_RRD]
    if tab != TABS[0] and not runs:
        raise ConfigError(f"--tab {tab}: {rrds[0]} is a sweep's comparison, one view without tabs; name a job's "
                          "directory for its tabs")
    shown = rrds[0] if tab == TABS[0] else runs[0]
    started = time.monotonic()

    def stage(line: str) -> None:
        print(f"flexilc: view: {line} ({time.monotonic() - started:.0f} s)", file=sys.stderr, flush=True)

    with tempfile.TemporaryDirectory(prefix="flexilc-view-") as tmp:
        webview.screenshot([shown, *view_blueprints([shown], tab, Path(tmp))], png, on_stage=stage)
    others = f" (the first of {len(rrds)} recordings; name another to render it)" if len(rrds) > 1 else ""
    print(f"flexilc: {shown}{others}, tab {tab} -> {png} ({time.monotonic() - started:.0f} s)")


def open_viewer(paths: list[Path], *, web: bool = False, screenshot: Path | None = None, tab: str = TABS[0]) -> None:
    """Open the recordings at ``paths`` together (see the module docstring).

    Parameters
    ----------
    paths : list of Path
        Run directories, sweep directories or .rrd files.
    web : bool
        Serve the web viewer on 127.0.0.1 (blocks until interrupted) instead of a native window.
    screenshot : Path, optional
        Render the first recording in the web viewer in headless Chromium to this PNG and return
        (:func:`shoot`).
    tab : str
        Tab of the runs' blueprint to open (one of ``TABS``).
    """
    check_tab(tab)
    rrds = recordings(paths)
    for path in paths:
        if (path / "multirun.yaml").exists() and not (path / OUT_DIR / SWEEP_RRD).exists():
            print(f"flexilc: `flexilc collect {path}` adds a recording that compares every job of the sweep",
                  file=sys.stderr)
    if screenshot is not None:
        shoot(rrds, screenshot, tab)
        return
    several = f"; pick one in the list on the left ({len(rrds)} recordings)" if len(rrds) > 1 else ""
    has_display = sys.platform in ("darwin", "win32") or bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))
    if web or has_display:
        with tempfile.TemporaryDirectory(prefix="flexilc-view-") as tmp:
            files = [*rrds, *view_blueprints(rrds, tab, Path(tmp))]
            if web:
                print(f"flexilc: serving {len(rrds)} recording(s); open {webview.viewer_url(WEB_PORT, GRPC_PORT)}"
                      f"{several}")
                raise SystemExit(subprocess.call(webview.viewer_command(files, WEB_PORT, GRPC_PORT)))
            print(f"flexilc: opening {len(rrds)} recording(s) in the Rerun viewer{several}")
            raise SystemExit(subprocess.call([*webview.rerun_command(), *map(str, files)]))
    files = " ".join(map(str, rrds))
    print(f"flexilc: no display here. To review {len(rrds)} recording(s):\n"
          f"  on a machine with a display:  rerun {files}\n"
          f"  or in a browser, from here:   flexilc view --web {' '.join(map(str, paths))}   (then open the printed URL)")

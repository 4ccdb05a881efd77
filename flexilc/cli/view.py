"""``flexilc view``: open one or many runs' recordings in the Rerun viewer.

Each run's ``run.rrd`` has its own recording id, so a sweep opens as one recording per job in
one viewer (pick them in the recordings panel on the left, or compare them one after another).
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import pyarrow.parquet as pq

from flexilc.errors import ConfigError
from flexilc.io import webview
from flexilc.io.parquet import SUMMARY_FILE
from flexilc.io.rerun_log import APPLICATION_ID, RRD_FILE, TABS, blueprint, check_tab
from flexilc.io.runinfo import RUN_FILE
from flexilc.io.runs import check_run

WEB_PORT, GRPC_PORT = 9090, 9876


def recordings(paths: list[Path]) -> list[Path]:
    """The .rrd files named by ``paths``: files as given, directories searched for run.rrd."""
    found: list[Path] = []
    for path in paths:
        if path.is_file():
            if path.suffix != ".rrd":
                raise ConfigError(f"not a Rerun recording (.rrd): {path}")
            found.append(path)
        elif path.is_dir():
            inside = [path / RRD_FILE] if (path / RRD_FILE).exists() else sorted(path.rglob(RRD_FILE))
            if not inside:
                raise ConfigError(f"no Rerun recording (run.rrd) at or below {path} "
                                  "(were the runs made with output.rerun=false?)")
            found += inside
        else:
            raise ConfigError(f"no such file or directory: {path}")
    for rrd in found:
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
    verify = [shutil.which("rerun") or "rerun", "rrd", "verify", str(rrd)]
    try:
        res = subprocess.run(verify, capture_output=True, text=True, timeout=120)
    except (OSError, subprocess.TimeoutExpired):
        return  # no verifier here: the viewer will report what it cannot read
    if res.returncode != 0:
        detail = next((line.strip() for line in res.stdout.splitlines() + res.stderr.splitlines()
                       if line.strip() and not line.startswith("Error")), "verification failed")
        detail = detail.replace(f'"{rrd}"', "").replace(str(rrd), "").strip(' :"')
        raise ConfigError(f"{rrd}: not a complete Rerun recording ({detail})")


def tab_blueprint(rrds: list[Path], tab: str, out_dir: Path) -> Path:
    """A blueprint file (.rbl) that opens ``tab`` for the runs of ``rrds``."""
    shapes = []
    for rrd in rrds:
        summary = rrd.parent / SUMMARY_FILE
        if not summary.exists():
            raise ConfigError(f"--tab needs the run's {SUMMARY_FILE} beside {rrd}")
        table = pq.read_table(summary, columns=["trial", "joint"])
        shapes.append((max(table.column("joint").to_pylist()), max(table.column("trial").to_pylist())))
    path = out_dir / f"{tab}.rbl"
    blueprint(max(s[0] for s in shapes), max(s[1] for s in shapes), tab=tab).save(APPLICATION_ID, path)
    return path


def open_viewer(paths: list[Path], *, web: bool = False, screenshot: Path | None = None, tab: str = TABS[0]) -> None:
    """Open the recordings at ``paths`` together (see the module docstring).

    Parameters
    ----------
    paths : list of Path
        Run directories, sweep directories or .rrd files.
    web : bool
        Serve the web viewer on 127.0.0.1 (blocks until interrupted) instead of a native window.
    screenshot : Path, optional
        Render the viewer in headless Chromium to this PNG and return.
    tab : str
        Tab of the blueprint the screenshot shows (one of ``TABS``).
    """
    check_tab(tab)
    rrds = recordings(paths)
    if screenshot is not None:
        with tempfile.TemporaryDirectory(prefix="flexilc-view-") as tmp:
            extra = [] if tab == TABS[0] else [tab_blueprint(rrds, tab, Path(tmp))]
            webview.screenshot([*rrds, *extra], screenshot)
        print(f"flexilc: {len(rrds)} recording(s), tab {tab} -> {screenshot}")
        return
    if web:
        print(f"flexilc: serving {len(rrds)} recording(s); open {webview.viewer_url(WEB_PORT, GRPC_PORT)}")
        raise SystemExit(subprocess.call(webview.viewer_command(rrds, WEB_PORT, GRPC_PORT)))
    has_display = sys.platform in ("darwin", "win32") or bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))
    viewer = shutil.which("rerun")
    if has_display and viewer:
        raise SystemExit(subprocess.call([viewer, *map(str, rrds)]))
    files = " ".join(map(str, rrds))
    print(f"flexilc: no display here. To review {len(rrds)} recording(s):\n"
          f"  on a machine with a display:  rerun {files}\n"
          f"  or in a browser, from here:   flexilc view --web {' '.join(map(str, paths))}   (then open the printed URL)")

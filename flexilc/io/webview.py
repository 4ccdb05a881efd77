"""Render recordings in the real Rerun web viewer, in headless Chromium, to a PNG.

This is what ``flexilc view --screenshot`` and the real-browser test use: the Rerun CLI serves
its web viewer and the recordings on loopback, Chromium opens it with every other host blocked,
and the page is driven over the DevTools protocol, waiting in real time until the picture is
stable (a ``--screenshot`` with a virtual time budget can catch the loading splash).

Needs ``chromium`` (Debian's package) and ``websocket-client`` (the ``browser`` extra).
"""

from __future__ import annotations

import base64
import importlib.util
import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
import urllib.parse
import urllib.request
from collections.abc import Callable, Sequence
from contextlib import ExitStack, contextmanager
from pathlib import Path

from flexilc.errors import ConfigError

CHROMIUM_NAMES = ("chromium", "chromium-browser", "google-chrome")
PROGRESS_EVERY_S = 10.0  # s between progress lines while the viewer loads


def find_chromium() -> str | None:
    """Path of a Chromium executable, or None."""
    for name in CHROMIUM_NAMES:
        path = shutil.which(name)
        if path:
            return path
    return None


#: What rerun-sdk's ``rerun`` script runs (its console-script entry point ``rerun_cli.__main__:main``);
#: ``python -m rerun_cli`` would drop the exit status.
RERUN_ENTRY = "import sys; from rerun_cli.__main__ import main; sys.exit(main())"


def rerun_command() -> list[str]:
    """The Rerun CLI of the environment flexilc runs in: rerun-sdk's own entry point run by this
    interpreter, so it is found whether or not that environment's ``bin`` is on PATH (a venv run by
    its full path, a pipx install), and it is the viewer of the rerun-sdk that wrote the
    recordings, not another one that PATH may name."""
    if importlib.util.find_spec("rerun_cli") is None:
        raise ConfigError(f"the Rerun viewer (rerun-sdk's rerun_cli) is not installed in {sys.prefix}; "
                          "pip install rerun-sdk there")
    return [sys.executable, "-c", RERUN_ENTRY]


def viewer_command(rrd_paths: Sequence[Path], web_port: int, grpc_port: int) -> list[str]:
    """The Rerun CLI call that serves ``rrd_paths`` in its web viewer on loopback only."""
    return [*rerun_command(), "--web-viewer", "--bind", "127.0.0.1", "--web-viewer-port", str(web_port),
            "--port", str(grpc_port), "--renderer", "webgl", *map(str, rrd_paths)]


def viewer_url(web_port: int, grpc_port: int) -> str:
    """URL of the web viewer page connected to the gRPC proxy that holds the recordings."""
    proxy = urllib.parse.quote(f"rerun+http://127.0.0.1:{grpc_port}/proxy", safe="")
    return f"http://127.0.0.1:{web_port}/?url={proxy}"


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _wait_http(url: str, timeout: float) -> str:
    deadline = time.monotonic() + timeout
    while True:
        try:
            with urllib.request.urlopen(url, timeout=2) as r:
                return r.read().decode()
        except OSError:
            if time.monotonic() > deadline:
                raise TimeoutError(f"nothing answered at {url} within {timeout:.0f} s") from None
            time.sleep(0.2)


@contextmanager
def _process(cmd: list[str], **kw):
    """Run ``cmd`` in its own process group and end the whole group on exit.

    (:func:`rerun_command` is a wrapper that starts the real binary as a child; ending only the
    wrapper would leave the viewer server running.)
    """
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True, **kw)
    try:
        yield proc
    finally:
        for sig in (signal.SIGTERM, signal.SIGKILL):
            try:
                os.killpg(proc.pid, sig)
                proc.wait(5)
                break
            except ProcessLookupError:
                break
            except subprocess.TimeoutExpired:
                continue


class _DevTools:
    """A minimal DevTools-protocol client over one page's websocket."""

    def __init__(self, ws_url: str):
        try:
            import websocket  # websocket-client, the ``browser`` extra
        except ImportError:
            raise ConfigError("screenshots need websocket-client: pip install 'flexilc[browser]'") from None

        self._ws = websocket.create_connection(ws_url, timeout=60, suppress_origin=True)
        self._id = 0

    def call(self, method: str, **params) -> dict:
        self._id += 1
        self._ws.send(json.dumps({"id": self._id, "method": method, "params": params}))
        while True:
            msg = json.loads(self._ws.recv())
            if msg.get("id") == self._id:
                if "error" in msg:
                    raise RuntimeError(f"DevTools {method}: {msg['error']}")
                return msg.get("result", {})

    def close(self) -> None:
        self._ws.close()


def screenshot(rrd_paths: Sequence[Path], out_png: Path, *, width: int = 1600, height: int = 1000,
               settle_s: float = 6.0, timeout_s: float = 120.0, chromium: str | None = None,
               on_stage: Callable[[str], None] | None = None) -> Path:
    """Open ``rrd_paths`` in the Rerun web viewer in headless Chromium and save a screenshot.

    Parameters
    ----------
    rrd_paths : sequence of Path
        Recordings to open together (each stays its own recording).
    out_png : Path
        Where the PNG goes.
    width, height : int
        Browser viewport, px.
    settle_s : float
        The picture must stay unchanged for this long (s, real time) before it is taken.
    timeout_s : float
        Give up after this long (s) and keep the last picture.
    chromium : str, optional
        Chromium executable; found on PATH by default.
    on_stage : callable, optional
        Called with one line at each stage (viewer started, browser started, page loading) and
        every :data:`PROGRESS_EVERY_S` seconds while the picture is still changing.

    Returns
    -------
    Path
        ``out_png``.
    """
    chromium = chromium or find_chromium()
    if chromium is None:
        raise ConfigError("no Chromium found (install Debian's chromium package)")
    try:
        return _screenshot(rrd_paths, Path(out_png), width, height, settle_s, timeout_s, chromium,
                           on_stage or (lambda line: None))
    except (TimeoutError, OSError) as exc:  # a viewer or browser that never answered, a port in use
        raise ConfigError(f"the web viewer could not be rendered: {exc}") from None


def _screenshot(rrd_paths: Sequence[Path], out_png: Path, width: int, height: int, settle_s: float,
                timeout_s: float, chromium: str, on_stage: Callable[[str], None]) -> Path:
    web_port, grpc_port, debug_port = _free_port(), _free_port(), _free_port()
    env = dict(os.environ, BROWSER="true")  # the Rerun CLI must not try to open a browser itself
    with ExitStack() as stack:
        on_stage(f"starting the Rerun web viewer on {len(rrd_paths)} file(s)")
        stack.enter_context(_process(viewer_command(rrd_paths, web_port, grpc_port), env=env))
        _wait_http(f"http://127.0.0.1:{web_port}/", 30)
        on_stage("starting headless Chromium")
        profile = stack.enter_context(tempfile.TemporaryDirectory(prefix="flexilc-chromium-"))
        stack.enter_context(_process([
            chromium, "--headless=new", "--no-sandbox", "--disable-gpu-sandbox", "--use-angle=swiftshader",
            "--enable-unsafe-swiftshader", "--disable-quic", "--no-first-run", "--disable-background-networking",
            "--disable-component-update", "--disable-sync", "--disable-extensions", f"--user-data-dir={profile}",
            "--host-resolver-rules=MAP * ~NOTFOUND, EXCLUDE 127.0.0.1", "--proxy-server=direct://",
            f"--window-size={width},{height}", f"--remote-debugging-port={debug_port}",
            "--remote-debugging-address=127.0.0.1", "about:blank"]))
        _wait_http(f"http://127.0.0.1:{debug_port}/json/version", 30)
        pages = json.loads(_wait_http(f"http://127.0.0.1:{debug_port}/json/list", 10))
        page = next(p for p in pages if p.get("type") == "page")
        tools = _DevTools(page["webSocketDebuggerUrl"])
        stack.callback(tools.close)
        tools.call("Emulation.setDeviceMetricsOverride", width=width, height=height, deviceScaleFactor=1, mobile=False)
        tools.call("Page.enable")
        tools.call("Page.navigate", url=viewer_url(web_port, grpc_port))
        on_stage(f"loading the recordings; the picture is taken once it is unchanged for {settle_s:.0f} s "
                 f"(at most {timeout_s:.0f} s)")
        png, last, stable_since = b"", b"", None
        start = time.monotonic()
        reported = start
        while time.monotonic() < start + timeout_s:
            time.sleep(1.0)
            png = base64.b64decode(tools.call("Page.captureScreenshot", format="png")["data"])
            if png == last:
                stable_since = stable_since or time.monotonic()
                if time.monotonic() - stable_since >= settle_s:
                    break
            else:
                last, stable_since = png, None
            if time.monotonic() - reported >= PROGRESS_EVERY_S:
                reported = time.monotonic()
                on_stage("still loading: the picture "
                         + (f"is unchanged for {reported - stable_since:.0f} s" if stable_since else "still changes"))
        else:
            on_stage(f"the picture still changed after {timeout_s:.0f} s; keeping the last one")
        out_png.parent.mkdir(parents=True, exist_ok=True)
        out_png.write_bytes(png)
    return out_png

"""A Rerun viewer started by ssmcheck and driven through rerun's viewer-control API.

The viewer is the native binary of the installed rerun-sdk wheel (rerun_cli/rerun, the one
`python -m rerun` runs), so the recording opens in the viewer of the pinned version. ssmcheck
starts the process itself (not `ViewerClient.spawn`): its output goes to a temporary log, not
the terminal, so a viewer that cannot start yields one line naming why (e.g. "No graphics
adapter was found"), and ssmcheck only ever stops the process it started, by its pid. The
control API is `rerun.experimental.ViewerClient` (experimental in rerun 0.41).
"""

from __future__ import annotations

import os
import socket
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from rerun.experimental import ViewerClient

from ..errors import SsmcheckError

#: How long the viewer may take to answer after its start, and to load a recording [s].
START_TIMEOUT_S = 20.0
LOAD_TIMEOUT_S = 300.0
POLL_S = 0.2
#: A screenshot is taken when two in a row agree, within this time [s], this far apart [s].
SETTLE_TIMEOUT_S = 60.0
SETTLE_PAUSE_S = 0.5
#: The headless viewer's window [logical points]: the docs' screenshots are made at this size.
HEADLESS_WINDOW = "1600x1000"
#: The viewer's panic lines that say why it could not start, first match wins.
_WHY_MARKERS = ("panicked at", "No graphics adapter", "Error:", "error:")


class ViewerError(SsmcheckError):
    """The Rerun viewer cannot be started or driven (no display, no graphics adapter)."""

    category = "viewer error"


@dataclass(frozen=True)
class Loaded:
    """A recording open in the viewer: its store id and the range of one timeline [ns]."""

    store_id: str
    start_ns: int | None
    end_ns: int | None


@dataclass(frozen=True)
class Cursor:
    """Where the viewer's time cursor sits (None: no timeline / no time set yet)."""

    timeline: str | None
    time_ns: int | None


def viewer_binary() -> Path:
    """The native viewer shipped in the installed rerun-sdk wheel."""
    import rerun_cli

    name = "rerun.exe" if sys.platform.startswith("win") else "rerun"
    return Path(rerun_cli.__file__).resolve().parent / name


def no_display_reason() -> str | None:
    """Why a GUI viewer cannot open a window here (Linux without X11/Wayland), else None."""
    if sys.platform.startswith("linux") and not (
        os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")
    ):
        return "no display (DISPLAY / WAYLAND_DISPLAY unset)"
    return None


def free_port() -> int:
    """A TCP port nobody listens on right now (the OS picks it)."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _why(log: Path) -> str:
    """The line of the viewer's output that says why it stopped (or its last line)."""
    try:
        lines = [ln.strip() for ln in log.read_text(errors="replace").splitlines() if ln.strip()]
    except OSError:
        return "no output"
    for marker in _WHY_MARKERS:
        for line in lines:
            if marker in line:
                return line[:200]
    return lines[-1][:200] if lines else "no output"


def _launch(args: list[str]) -> tuple[subprocess.Popen[bytes], Path]:
    """Start the viewer process, its output into a temporary log file."""
    fd, name = tempfile.mkstemp(prefix="ssmcheck-rerun-viewer-", suffix=".log")
    log = Path(name)
    try:
        process = subprocess.Popen(
            args,
            stdin=subprocess.DEVNULL,
            stdout=fd,
            stderr=subprocess.STDOUT,
            start_new_session=True,  # a GUI viewer outlives ssmcheck and never gets our Ctrl-C
            env={**os.environ, "RERUN_APP_ONLY": "true"},  # no analytics prompt
        )
    except OSError as exc:
        log.unlink(missing_ok=True)
        raise ViewerError(f"cannot start the Rerun viewer: {exc.strerror or exc}") from None
    finally:
        os.close(fd)
    return process, log


def _connect(process: subprocess.Popen[bytes], log: Path, port: int) -> ViewerClient:
    """A client of the started viewer, once it answers (its gRPC server starts first)."""
    deadline = time.monotonic() + START_TIMEOUT_S
    while True:
        if process.poll() is not None:
            raise ViewerError(f"the Rerun viewer stopped at its start: {_why(log)}")
        try:
            client = ViewerClient.connect(f"rerun+http://127.0.0.1:{port}/proxy")
            client.get_state()
            return client
        except (ConnectionError, RuntimeError, OSError):
            if time.monotonic() > deadline:
                raise ViewerError(f"the Rerun viewer did not answer within {START_TIMEOUT_S:.0f} s") from None
            time.sleep(POLL_S)


def _stop(process: subprocess.Popen[bytes]) -> None:
    """Stop the viewer process ssmcheck started (by its pid): terminate, then kill."""
    if process.poll() is None:
        process.terminate()
        try:
            process.wait(timeout=5)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait(timeout=5)


class Viewer:
    """A viewer process ssmcheck started (GUI: detached, it outlives ssmcheck; headless: stopped
    by `close`) and the client that drives it."""

    def __init__(self, client: ViewerClient, process: subprocess.Popen[bytes], log: Path, *, headless: bool):
        self.client = client
        self.process = process
        self.log = log
        self.headless = headless

    @classmethod
    def start(cls, *, headless: bool, port: int | None = None) -> Viewer:
        """Start a viewer on `port` (None: a free one) and wait until it answers."""
        if not headless and (why := no_display_reason()):
            raise ViewerError(f"{why}: no window can open (--screenshot runs the viewer headless)")
        binary = viewer_binary()
        if not binary.is_file():
            raise ViewerError(f"the Rerun viewer is not installed with rerun-sdk ({binary} missing)")
        port = port or free_port()
        args = [str(binary), "--port", str(port), "--hide-welcome-screen", "--memory-limit", "75%"]
        if headless:
            args += ["--headless", "--window-size", HEADLESS_WINDOW]
        process, log = _launch(args)
        try:
            client = _connect(process, log, port)
        except BaseException:
            _stop(process)
            log.unlink(missing_ok=True)
            raise
        return cls(client, process, log, headless=headless)

    def open(self, path: Path, timeline: str) -> Loaded:
        """Open a local .rrd and wait until it is loaded; the range of `timeline` in it."""
        try:
            opened = self.client.open(str(path.resolve()))
        except (ConnectionError, RuntimeError) as exc:
            raise ViewerError(f"the Rerun viewer cannot open the recording: {exc}") from None
        if not opened.store_ids:
            raise ViewerError("the Rerun viewer opened no recording from the file")
        store_id = opened.store_ids[0]
        deadline = time.monotonic() + LOAD_TIMEOUT_S
        while True:
            state = self.client.get_state()
            rec = next((r for r in state.recordings if r.store_id == store_id), None)
            line = next((t for t in rec.timelines if t.name == timeline), None) if rec else None
            if not state.loading and line is not None and line.end is not None:
                return Loaded(store_id, line.start, line.end)
            if not state.loading and rec is not None and rec.timelines and line is None:
                return Loaded(store_id, None, None)  # loaded, no such timeline
            if time.monotonic() > deadline:
                raise ViewerError(
                    f"the Rerun viewer did not load the recording within {LOAD_TIMEOUT_S:.0f} s"
                )
            time.sleep(POLL_S)

    def cursor(self, store_id: str) -> Cursor:
        """Where the recording's time cursor is, as the viewer reports it."""
        rec = next((r for r in self.client.get_state().recordings if r.store_id == store_id), None)
        if rec is None:
            return Cursor(None, None)
        return Cursor(rec.current_timeline, rec.current_time)

    def seek(self, store_id: str, timeline: str, time_ns: int) -> Cursor:
        """Put the cursor at `time_ns` on `timeline`, paused; the cursor the viewer then reports."""
        stamp = np.datetime64(int(time_ns), "ns")
        self.client.set_time(timeline=timeline, timestamp=stamp, play_state="paused", recording=store_id)
        deadline = time.monotonic() + START_TIMEOUT_S
        while (cur := self.cursor(store_id)) != Cursor(timeline, int(time_ns)):
            if time.monotonic() > deadline:
                raise ViewerError(
                    f"the Rerun viewer did not move its cursor to {time_ns} ns on {timeline} "
                    f"(it reports {cur.time_ns} on {cur.timeline})"
                )
            time.sleep(POLL_S)
        return cur

    def screenshot(self) -> bytes:
        """The whole viewer window as PNG bytes, once two in a row are identical: after open the
        viewer fetches the chunks at the cursor (the clouds) on demand, and its notices fade."""
        deadline = time.monotonic() + SETTLE_TIMEOUT_S
        last = self.client.take_screenshot()
        while time.monotonic() < deadline:
            time.sleep(SETTLE_PAUSE_S)
            png = self.client.take_screenshot()
            if png == last:
                return png
            last = png
        return last

    def close(self) -> None:
        """Stop a headless viewer (the process ssmcheck started, by its pid); a GUI one stays."""
        if self.headless:
            _stop(self.process)
        self.log.unlink(missing_ok=True)  # a running GUI viewer keeps writing to its open fd

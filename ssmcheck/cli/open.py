"""`ssmcheck open REC.rrd [--at TIME] [--port N] [--screenshot PNG]`: a recording in the Rerun
viewer, its time cursor at the first violation's peak (CONTRACT §5 `--rrd`)."""

from __future__ import annotations

import re
from pathlib import Path
from typing import TYPE_CHECKING

import click
import numpy as np

from ..errors import UsageError
from . import guarded, main

if TYPE_CHECKING:
    from ..rerun_rec.opening import Placed

#: --at as a UTC time: date, optional time to the ns (the offset already stripped).
_ISO_UTC = re.compile(r"\d{4}-\d{2}-\d{2}([T ]\d{2}:\d{2}(:\d{2}(\.\d{1,9})?)?)?")


def parse_at(text: str) -> int:
    """--at as a stamp [ns since the epoch]: an integer of ns, or ISO 8601 UTC such as
    2024-05-31T16:08:38.250Z (up to 9 decimals; a trailing Z or +00:00, no other offset)."""
    value = text.strip()
    if value.isdigit():
        return int(value)
    for utc_suffix in ("Z", "z", "+00:00"):
        if value.endswith(utc_suffix):
            value = value[: -len(utc_suffix)]
            break
    bad = UsageError(f"--at {text!r}: give a stamp in ns or a UTC time such as 2024-05-31T16:08:38.250Z")
    if not _ISO_UTC.fullmatch(value):  # another offset is refused, not shifted
        raise bad
    try:
        stamp = np.datetime64(value, "ns")
    except ValueError:
        raise bad from None
    if np.isnat(stamp):
        raise bad
    return int(stamp.astype(np.int64))


def check_recording(path: Path) -> None:
    """REC must be an existing .rrd file (its content is checked by reading it)."""
    if not path.exists():
        raise UsageError("no such file", file=str(path))
    if not path.is_file():
        raise UsageError("not a file (give a Rerun recording, .rrd)", file=str(path))
    if path.suffix.lower() != ".rrd":
        raise UsageError("not a .rrd file (give a Rerun recording written by view or --rrd)", file=str(path))


def where_line(path: Path, placed: Placed, at_given: bool) -> str:
    """The one line saying where the recording opened."""
    from ..report.timefmt import utc

    if not placed.moved:
        if placed.opening is None:
            return f"{path}: records no opening time (not written by ssmcheck): opened at the start"
        return f"{path}: no violation: opened at the start"
    ns = placed.cursor.time_ns
    what = "--at" if at_given else "the first violation's peak"
    return f"{path}: opened at {what}, {utc(ns, 9)} (stamp {ns} ns on {placed.cursor.timeline}), paused"


def show(path: Path, at_ns: int | None, *, headless: bool, port: int | None) -> tuple[str, bytes | None]:
    """Open `path` in a new viewer and place its cursor; (where line, screenshot PNG if headless)."""
    from ..rerun_rec.opening import open_at, read_opening
    from ..rerun_rec.viewer import Viewer

    opening = read_opening(path)  # a bad file is reported before a viewer starts
    viewer = Viewer.start(headless=headless, port=port)
    try:
        placed = open_at(viewer, path, opening, at_ns)
        png = viewer.screenshot() if headless else None
    finally:
        viewer.close()  # stops a headless viewer; a GUI one stays open
    return where_line(path, placed, at_ns is not None), png


@main.command("open")
@click.argument("recording", type=click.Path(path_type=Path))
@click.option(
    "--at",
    "at",
    default=None,
    metavar="TIME",
    help="Open at this stamp instead: ns since the epoch (the evidence card's number) or UTC "
    "ISO 8601 (2024-05-31T16:08:38.250Z).",
)
@click.option(
    "--port",
    type=click.IntRange(1, 65535),
    default=None,
    help="Port of the viewer to start [default: a free one].",
)
@click.option(
    "--screenshot",
    "screenshot",
    type=click.Path(dir_okay=False, path_type=Path),
    default=None,
    help="Run the viewer headless, save a PNG of it at the opening time and quit.",
)
@guarded
def open_cmd(recording: Path, at: str | None, port: int | None, screenshot: Path | None) -> None:
    """Open a Rerun recording in the viewer of the installed rerun-sdk, paused at the first
    violation's peak on the `stamp` timeline (a recording without a violation opens at its
    start). Prints one line saying where it opened. The viewer is driven through rerun's
    viewer-control API (experimental in rerun-sdk 0.41); it needs a display and a Vulkan
    adapter (Mesa lavapipe will do), headless only the adapter. Exits 2 when the file is not a
    recording or the viewer cannot start.

    \b
    Examples:
      ssmcheck open run.rrd
      ssmcheck open run.rrd --at 1717171718250000000
      ssmcheck open run.rrd --at 2024-05-31T16:08:38.250Z
      ssmcheck open run.rrd --screenshot first-violation.png
    """
    from .outputs import Wanted, plan_outputs, write_output

    check_recording(recording)
    at_ns = parse_at(at) if at is not None else None
    plan = plan_outputs([Wanted("--screenshot", screenshot)], [recording])
    line, png = show(recording, at_ns, headless=screenshot is not None, port=port)
    click.echo(line)
    if screenshot is not None and png is not None:
        write_output(plan["--screenshot"], png)
        click.echo(f"wrote {screenshot} ({len(png)} bytes)")

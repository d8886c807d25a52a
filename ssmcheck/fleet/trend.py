"""One trend figure per cell: the worst utilisation of each recording over recording time.

x: the recording's first message stamp (UTC); y: its worst utilisation (1 = the bound; an
infinite utilisation is drawn at the top edge as a triangle). Recordings without a cycle are
left out. Deterministic PNG bytes (no timestamp metadata).
"""

from __future__ import annotations

import datetime as _dt
import io
import math
import re
from pathlib import Path
from typing import Any

from matplotlib import dates as mdates
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

COLOURS = {0: "#2e7d32", 1: "#c62828", 2: "#6a1b9a", 3: "#9e9e9e", 4: "#000000"}


def slug(cell: str) -> str:
    """A file-name-safe form of a cell label."""
    return re.sub(r"[^A-Za-z0-9._-]+", "_", cell).strip("._") or "cell"


def _points(recordings: list[dict[str, Any]]) -> list[tuple[float, float, int]]:
    """(matplotlib date number, worst utilisation, exit status), in time order."""
    out = []
    for r in recordings:
        u, t0 = r.get("worst_utilisation"), r.get("first_stamp_ns")
        if t0 is None or u is None:
            continue
        value = math.inf if u == "inf" else float(u)
        when = float(mdates.date2num(_dt.datetime.fromtimestamp(t0 / 1e9, _dt.UTC)))
        out.append((when, value, int(r["exit_status"])))
    return sorted(out, key=lambda p: p[0])


def trend_png(cell: str, recordings: list[dict[str, Any]]) -> bytes | None:
    """The PNG of one cell's trend, or None when none of its recordings has a cycle."""
    points = _points(recordings)
    if not points:
        return None
    finite = [u for _, u, _ in points if math.isfinite(u)]
    top = max([1.2, *[u * 1.1 for u in finite]])
    fig = Figure(figsize=(7.0, 3.2), layout="constrained")
    ax = fig.subplots()
    ax.plot([p[0] for p in points], [min(p[1], top) for p in points], color="#90a4ae", lw=0.8, zorder=1)
    for when, u, status in points:
        ax.scatter(
            [when],
            [min(u, top)],
            color=COLOURS[status],
            marker="^" if not math.isfinite(u) else "o",
            zorder=2,
        )
    ax.xaxis_date(tz=_dt.UTC)
    first, last = points[0][0], points[-1][0]
    if last - first < 1.0 / 24:  # one hour at most (date numbers are days): a readable axis
        ax.set_xlim(first - 1.0 / 24, last + 1.0 / 24)
    ax.axhline(1.0, color="#c62828", ls="--", lw=1.0, label="bound (utilisation 1)")
    ax.set_ylim(0.0, top * 1.05)
    ax.set_ylabel("worst utilisation")
    ax.set_xlabel("recording start (UTC)")
    ax.set_title(f"cell {cell}: worst utilisation per recording ({len(points)})")
    ax.legend(loc="upper left", fontsize=8)
    fig.autofmt_xdate()
    FigureCanvasAgg(fig)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=100, metadata={"Software": None})
    return buf.getvalue()


def write_trends(folder: Path, recordings: list[dict[str, Any]]) -> dict[str, str]:
    """One PNG per cell into folder; returns cell -> file name (cells with a figure only)."""
    cells: dict[str, list[dict[str, Any]]] = {}
    for r in recordings:
        cells.setdefault(r["cell"], []).append(r)
    out: dict[str, str] = {}
    used: set[str] = set()
    for cell in sorted(cells):
        png = trend_png(cell, cells[cell])
        if png is None:
            continue
        name, n = slug(cell), 1
        while name in used:
            n += 1
            name = f"{slug(cell)}-{n}"
        used.add(name)
        folder.mkdir(parents=True, exist_ok=True)
        (folder / f"{name}.png").write_bytes(png)
        out[cell] = f"{folder.name}/{name}.png"
    return out

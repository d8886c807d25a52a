"""The evidence folder of a recording's report: one scene PNG per violation interval, the cards.

`write_cards(folder, result, mcaps)` draws DIR/evidence/violation-NN.png for every interval
whose peak scene a PeakSink kept and returns the cards' contexts. The evidence MCAPs
(DIR/evidence/violation-NN.mcap) are written by the CLI (reading logs is not the report's
job) and passed in as paths relative to the report folder.
"""

from __future__ import annotations

import base64
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from ..audit.result import RecordingResult
from .cards import CardFiles, cycle_width_ns, evidence_card, match_peaks
from .snapshot import scene_png
from .timefmt import utc

EVIDENCE_DIR = "evidence"


def evidence_name(index: int) -> str:
    """The file stem of interval `index` (from 1): violation-01, violation-02, ..."""
    return f"violation-{index:02d}"


def write_cards(folder: Path, result: RecordingResult, mcaps: Sequence[str] = ()) -> list[dict[str, Any]]:
    """Draw the scene snapshots into folder/evidence/ and return one card per violation."""
    if not result.violations:
        return []
    out = folder / EVIDENCE_DIR
    out.mkdir(parents=True, exist_ok=True)
    names = result.config.region_names()
    width = cycle_width_ns(result.cycles)
    cards = []
    for i, (interval, snap) in enumerate(zip(result.violations, match_peaks(result)), start=1):
        png, src = "", ""
        if snap is not None:
            png = f"{EVIDENCE_DIR}/{evidence_name(i)}.png"
            title = f"violation {i}: peak utilisation {snap.utilisation:.4g} at {utc(snap.stamp_ns)}"
            data = scene_png(snap, list(names), title)
            (folder / png).write_bytes(data)
            src = "data:image/png;base64," + base64.b64encode(data).decode("ascii")
        mcap = mcaps[i - 1] if i - 1 < len(mcaps) else ""
        card = evidence_card(i, interval, result, snap, CardFiles(png, mcap), width)
        cards.append({**card, "src": src})
    return cards

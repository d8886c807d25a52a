"""Where a recording opens: the first violation's peak, stored in the recording, and the viewer's
time cursor put there (CONTRACT §5 `--rrd`: "opens ... at the first violation").

The writer stores the opening as a recording property (`/__properties/ssmcheck_opening`: the
timeline, the peak's stamp [ns since the epoch], the number of violation intervals), a static
entity read back through the file's footer index, so no cloud is decoded to find it. It is not
taken from the viewer's blueprint after open: the viewer may show an earlier blueprint of the
file (rerun 0.41 registers a local .rrd with its catalog and showed the first, whole-range one)
or one the user saved, and a wrong opening would look right. A recording written by ssmcheck
0.2 has no property; its blueprint's time selection, which starts at the first peak, is used.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from pathlib import Path

import rerun as rr
from rerun.chunk import RrdReader

from ..errors import InputError, UsageError
from .viewer import Cursor, Viewer

OPENING_PROPERTY = "ssmcheck_opening"
TIMELINE = "stamp"
_ENTITY = f"/__properties/{OPENING_PROPERTY}"
_SELECTION = "TimePanelBlueprint:time_selection"


@dataclass(frozen=True)
class Opening:
    """Where a recording opens: time_ns [ns since the epoch] on `timeline` (the first
    violation's peak), None when it has no violation; `violations`: its intervals (None: not
    recorded, a 0.2 recording)."""

    timeline: str
    time_ns: int | None
    violations: int | None


@dataclass(frozen=True)
class Placed:
    """A recording opened in a viewer: what it records, where the cursor was put (None: left)."""

    store_id: str
    opening: Opening | None
    cursor: Cursor
    moved: bool


def write_opening(rec: rr.RecordingStream, peak_ns: int | None, violations: int) -> None:
    """Store the opening in the recording: the first violation's peak [ns], or none."""
    time_ns = None if peak_ns is None else int(peak_ns)  # a None is left out of the property
    rec.send_property(
        OPENING_PROPERTY, rr.AnyValues(timeline=TIMELINE, violations=int(violations), time_ns=time_ns)
    )


def _first(batch: dict[str, list[object]], column: str) -> object | None:
    """The first value of a list-typed column of a one-row property chunk."""
    cells = batch.get(column) or [None]
    cell = cells[-1]
    return cell[0] if isinstance(cell, list) and cell else None


def _reader(path: Path) -> RrdReader:
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # "no footer" is reported below, as one line
            reader = RrdReader(path)
            if not reader.recordings():
                raise InputError("the file holds no Rerun recording", file=str(path))
            return reader
    except RuntimeError as exc:
        cause = str(exc).split(": ", 1)[-1]
        raise InputError(f"not a readable Rerun recording ({cause})", file=str(path)) from None


def _from_property(reader: RrdReader, path: Path) -> Opening | None:
    try:
        store = reader.store()
    except (RuntimeError, ValueError):
        raise InputError(
            "the recording has no footer index (unfinished or damaged)", file=str(path)
        ) from None
    for chunk in store.stream().filter(content=_ENTITY).to_chunks():
        batch = chunk.to_record_batch().to_pydict()
        time_ns, count = _first(batch, "time_ns"), _first(batch, "violations")
        timeline = _first(batch, "timeline")
        return Opening(
            str(timeline or TIMELINE),
            None if time_ns is None else int(str(time_ns)),
            None if count is None else int(str(count)),
        )
    return None


def _from_blueprint(reader: RrdReader) -> Opening | None:
    """The time selection of the file's last blueprint that has one (ssmcheck 0.2's writer)."""
    found: int | None = None
    for entry in reader.blueprints():
        chunks = reader.store(store=entry).stream().filter(content="/time_panel", components=_SELECTION)
        for chunk in chunks.to_chunks():
            selection = _first(chunk.to_record_batch().to_pydict(), _SELECTION)
            if isinstance(selection, dict) and selection.get("min") is not None:
                found = int(selection["min"])
    return None if found is None else Opening(TIMELINE, found, None)


def read_opening(path: Path) -> Opening | None:
    """The opening a recording stores; None when it stores none (not written by ssmcheck).

    Raises InputError when the file is not a readable, finished Rerun recording.
    """
    reader = _reader(path)
    recorded = _from_property(reader, path)
    if recorded is not None:
        return recorded
    apps = {entry.application_id for entry in reader.recordings()}
    return _from_blueprint(reader) if "ssmcheck" in apps else None


def open_at(viewer: Viewer, path: Path, opening: Opening | None, at_ns: int | None = None) -> Placed:
    """Open `path` in `viewer` and put its cursor, paused, at `at_ns` or else at its `opening`
    (read_opening: the first violation's peak). Without either the cursor is left where the
    viewer puts it (the recording's start)."""
    loaded = viewer.open(path, TIMELINE)
    target = at_ns if at_ns is not None else (opening.time_ns if opening else None)
    if target is None:
        return Placed(loaded.store_id, opening, viewer.cursor(loaded.store_id), moved=False)
    if loaded.start_ns is None or loaded.end_ns is None:
        raise InputError(f"the recording has no {TIMELINE} timeline", file=str(path))
    if not loaded.start_ns <= target <= loaded.end_ns:
        raise UsageError(
            f"{target} ns is outside the recording's {TIMELINE} range "
            f"[{loaded.start_ns}, {loaded.end_ns}] ns",
            file=str(path),
        )
    cursor = viewer.seek(loaded.store_id, TIMELINE, target)
    return Placed(loaded.store_id, opening, cursor, moved=True)

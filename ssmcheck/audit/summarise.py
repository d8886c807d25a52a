"""From the rows of one recording to its RecordingResult: typed table (or its spill), intervals,
exit status."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import pandas as pd

from ..config import CellConfig
from ..logs.source import sha256_file
from ..logs.types import FileInfo, RecordingInfo
from ..status import ExitStatus, most_severe
from .assumptions import assumptions
from .intervals import unverifiable_intervals, violation_intervals
from .result import RecordingResult, UnverifiableInterval
from .rows import RowStore, cycles_frame
from .spill import CycleSpill
from .timeline import recording_name

if TYPE_CHECKING:
    from ..robot import RobotModel


def exit_status(damaged: bool, violations: int, unverifiable: int) -> ExitStatus:
    """INPUT_ERROR when damaged, then VIOLATION, then NOT_VERIFIABLE, else COMPLIANT."""
    found = (
        (ExitStatus.INPUT_ERROR, damaged),
        (ExitStatus.VIOLATION, violations),
        (ExitStatus.NOT_VERIFIABLE, unverifiable),
    )
    return most_severe(status for status, present in found if present)


#: The columns the intervals and the exit status are computed from (not the whole table).
SUMMARY_COLUMNS = (
    "t",
    "stamp_ns",
    "status",
    "utilisation",
    "utilisation_measured",
    "segment",
    "body_region",
    "reason",
)


def recording_result(
    rows: RowStore, info: RecordingInfo, cfg: CellConfig, model: RobotModel, name: str
) -> RecordingResult:
    """The result of one recording from its rows (all added) and what the reader found.

    A spilled table stays on disk: the intervals and counts read only SUMMARY_COLUMNS."""
    first = info.first_ns if info.first_ns is not None else (rows.first_stamp_ns or 0)
    finished = rows.finish(first)
    spill = finished if isinstance(finished, CycleSpill) else None
    df = finished if isinstance(finished, pd.DataFrame) else finished.frame(SUMMARY_COLUMNS)
    violations = violation_intervals(df)
    unverifiable = unverifiable_intervals(df, info, first)
    n_viol = int((df["status"] == "violation").sum()) if len(df) else 0
    n_unv = int((df["status"] == "unverifiable").sum()) if len(df) else 0
    if len(df) == 0 and not unverifiable:
        unverifiable.append(UnverifiableInterval(0.0, 0.0, first, first, 0, "no cycle in the log"))
    return RecordingResult(
        name=name,
        info=info,
        config=cfg,
        model_sha256=model.sha256,
        model_summary=model.summary(),
        cycles=None if spill is not None else df,
        violations=violations,
        unverifiable=unverifiable,
        assumptions=assumptions(cfg, model, info),
        exit_status=exit_status(bool(info.damage), n_viol, n_unv + len(unverifiable)),
        spill=spill,
    )


def failed_result(
    paths: Sequence[Path], cfg: CellConfig, model: RobotModel | None, error: str
) -> RecordingResult:
    """A result for a recording that could not be read at all: no cycles, INPUT_ERROR."""
    info = RecordingInfo(name=recording_name(paths))
    for p in paths:
        p = Path(p)
        # every file of a bag directory (metadata.yaml and its .mcap / .db3 / compressed files)
        files = sorted(f for f in p.iterdir() if f.is_file()) if p.is_dir() else [p]
        for f in files:
            try:
                info.files.append(FileInfo(f, f.stat().st_size, sha256_file(f)))
            except OSError:
                pass
    return RecordingResult(
        name=info.name,
        info=info,
        config=cfg,
        model_sha256=model.sha256 if model is not None else "",
        model_summary=model.summary() if model is not None else {},
        cycles=cycles_frame([], 0),
        assumptions=[],
        exit_status=ExitStatus.INPUT_ERROR,
        error=error,
    )

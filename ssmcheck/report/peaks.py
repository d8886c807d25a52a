"""PeakSink: keeps the scene at the peak cycle of each violation interval (for the evidence cards).

A CycleSink (see audit.result.CycleSink) that follows runs of consecutive violating cycles as
the audit emits them, exactly as audit.violation_intervals groups them, and keeps for each run
only its peak cycle (the first of the largest utilisation, over the checked and the measured
velocity): segment ends, the cloud (at most MAX_POINTS, the binding point always kept), the
binding pair, q and the checked velocity. Memory stays bounded: one snapshot per interval, at
most MAX_INTERVALS of them.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..audit.result import PeakSnapshot, RecordingResult
from ..criterion.types import RobotState
from ..logs.types import Cycle

#: Points kept of a peak cycle's cloud (evenly subsampled; the binding point is always kept).
MAX_POINTS = 6000
#: Violation intervals whose peak scene is kept (later ones get a card without a snapshot).
MAX_INTERVALS = 200


def _peak_utilisation(row: dict[str, Any]) -> float:
    """max(utilisation, utilisation_measured), NaN as -inf (as violation_intervals does)."""
    vals = [row.get("utilisation"), row.get("utilisation_measured")]
    finite = [float(v) for v in vals if v is not None and not (isinstance(v, float) and math.isnan(v))]
    return max(finite) if finite else -math.inf


def _subsample(points: np.ndarray, region: np.ndarray, keep: int) -> tuple[np.ndarray, np.ndarray]:
    n = len(points)
    if n <= MAX_POINTS:
        return np.array(points, dtype=float), np.array(region)
    idx = np.unique(np.append(np.linspace(0, n - 1, MAX_POINTS - 1).astype(int), keep if keep >= 0 else 0))
    return np.array(points[idx], dtype=float), np.array(region[idx])


class PeakSink:
    """Collects one PeakSnapshot per violation interval; close() stores them on the result."""

    def __init__(self, segment_labels: tuple[str, ...], joint_names: tuple[str, ...]) -> None:
        self.segment_labels = tuple(segment_labels)
        self.joint_names = tuple(joint_names)
        self.peaks: list[PeakSnapshot] = []
        self._current: PeakSnapshot | None = None

    def add(self, cycle: Cycle, row: dict[str, Any], state: RobotState | None) -> None:
        """Follow the current run of violating cycles; keep its peak."""
        if row.get("status") != "violation":
            self._end_run()
            return
        if len(self.peaks) >= MAX_INTERVALS:
            return
        util = _peak_utilisation(row)
        if self._current is not None and not util > self._current.utilisation:
            return
        self._current = self._snapshot(cycle, row, state, util)

    def _end_run(self) -> None:
        if self._current is not None:
            self.peaks.append(self._current)
            self._current = None

    def _snapshot(
        self, cycle: Cycle, row: dict[str, Any], state: RobotState | None, util: float
    ) -> PeakSnapshot:
        measured = row.get("binding_velocity") == "measured"
        qd = cycle.qd_meas if measured or row.get("checked_velocity") == "measured" else cycle.qd_cmd
        points, region = _subsample(
            np.asarray(cycle.points), np.asarray(cycle.region), int(row.get("binding_point", -1))
        )
        link, point = row.get("binding_link_xyz"), row.get("binding_point_xyz")
        empty = np.zeros((0, 3))
        return PeakSnapshot(
            stamp_ns=int(cycle.stamp_ns),
            utilisation=util,
            r_a=np.array(state.r_a, dtype=float) if state is not None else empty,
            r_b=np.array(state.r_b, dtype=float) if state is not None else empty,
            segments=self.segment_labels,
            points=points,
            region=region,
            link_xyz=None if link is None else np.array(link, dtype=float),
            point_xyz=None if point is None else np.array(point, dtype=float),
            joint_names=self.joint_names,
            q=None if cycle.q is None else np.array(cycle.q, dtype=float),
            qd=None if qd is None else np.array(qd, dtype=float),
            velocity_source="measured" if measured else str(row.get("checked_velocity") or "command"),
        )

    def close(self, result: RecordingResult) -> None:
        self._end_run()
        result.peaks = list(self.peaks)

    def abort(self) -> None:
        self.peaks, self._current = [], None

"""RerunSink: the CycleSink that writes an audit's Rerun recording (.rrd).

Entities (all spatial ones in the model's base frame [m]):

- ``robot/...``: URDF visual meshes, joint transforms per cycle (``robot/joints/<joint>``)
- ``world/segments``: the checked segments, the binding one coloured by utilisation
- ``world/human``: the human cloud, class id = body region index (``CellConfig.region_names()``)
- ``world/binding``: arrow from the binding link point to the binding human point,
  labelled with utilisation and margin
- ``world/violation``: the same arrow, red and thick, only during violating cycles
- ``metrics/...``: Scalars time series (see series.py)
- ``events/violations``: one TextLog (WARN) per violation interval, at its start
- ``events/unverifiable``: one TextLog (WARN) per unverifiable interval
- ``events/recording``: summary, damage (ERROR), notes (INFO)
- ``__properties/ssmcheck_opening``: where the recording opens (opening.py)

Timelines: ``stamp`` (header-stamp time, datetime64[ns]) and ``cycle`` (cycle index).
"""

from __future__ import annotations

import math
import uuid
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import rerun as rr

from ..audit.result import RecordingResult
from ..config import CellConfig
from ..criterion.types import RobotState
from ..errors import UsageError
from ..logs.types import Cycle
from .blueprint import default_blueprint
from .clouds import DEFAULT_WINDOW_NS, CloudDecision, CloudSelector
from .opening import write_opening
from .robot_visual import RobotVisual
from .series import SeriesBuffer
from .style import GREY, VIOLATION_RED, annotation_context, utilisation_colors

HUMAN = "world/human"
SEGMENTS = "world/segments"
BINDING = "world/binding"
VIOLATION = "world/violation"
EV_VIOLATIONS = "events/violations"
EV_UNVERIFIABLE = "events/unverifiable"
EV_RECORDING = "events/recording"
SPATIAL = (HUMAN, SEGMENTS, BINDING, VIOLATION)

POINT_RADIUS = 0.008  # [m]
SEGMENT_RADIUS = 0.01  # [m]
ARROW_RADIUS = 0.006  # [m]
VIOLATION_RADIUS = 0.015  # [m]


def _fmt(value: Any, digits: int = 3) -> str:
    """A number for a label: 'inf', 'n/a' for missing/nan, else fixed digits."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        return "n/a"
    if math.isnan(v):
        return "n/a"
    if math.isinf(v):
        return "inf" if v > 0 else "-inf"
    return f"{v:.{digits}f}"


def _stamp(ns: int) -> np.datetime64:
    return np.datetime64(int(ns), "ns")


def peak_stamp_ns(v: Any, first_ns: int) -> int:
    """The stamp [ns] of a violation interval's peak (peak_t is seconds since first_ns)."""
    stamp = int(first_ns) + int(round(float(v.peak_t) * 1e9))
    return min(max(stamp, int(v.start_ns)), int(v.end_ns))


def first_violation_focus(result: RecordingResult) -> tuple[int, int] | None:
    """(peak_ns, end_ns) of the first violation interval, None without one."""
    if not result.violations:
        return None
    first = result.info.first_ns if result.info.first_ns is not None else 0
    v = result.violations[0]
    return peak_stamp_ns(v, first), int(v.end_ns)


class RerunSink:
    """Writes one recording; feed it with `add` per cycle (in order), then `close(result)`.

    path: the .rrd file to write. cfg: the cell (region names). model: the RobotModel
    (urdf_path, package_dirs, base_frame, segment_labels, urdf_joint_values(q)).
    cloud_every: keep every N-th cloud away from violations (None: every cycle for the first
    3000 cycles, then every 10th). max_points: at most N points per cloud away from
    violations (None: all). violation_window: clouds within this many seconds of a violating
    cycle are always kept whole [s].
    """

    def __init__(
        self,
        path: Path,
        cfg: CellConfig,
        model: Any,
        *,
        cloud_every: int | None = None,
        max_points: int | None = None,
        recording_name: str = "ssmcheck audit",
        violation_window: float = DEFAULT_WINDOW_NS * 1e-9,
    ) -> None:
        self.path = Path(path)
        if not self.path.parent.is_dir():
            raise UsageError("the directory for the recording does not exist", file=str(self.path))
        self.model = model
        self.region_names = cfg.region_names()
        self.segment_labels = list(getattr(model, "segment_labels", []) or [])
        self.selector = CloudSelector(cloud_every, max_points, int(round(violation_window * 1e9)))
        self.notes: list[str] = []
        self.size_bytes: int | None = None
        self.n_cycles = 0
        self.n_clouds = 0
        self._in_violation = False
        self._closed = False
        self.rec = rr.RecordingStream("ssmcheck", recording_id=uuid.uuid4())
        try:
            self.rec.save(self.path, default_blueprint=default_blueprint())
        except Exception as exc:
            raise UsageError(f"cannot write the recording: {exc}", file=str(self.path)) from None
        self.rec.send_recording_name(recording_name)
        self._static_scene()
        self.robot = RobotVisual(model, self.rec)
        self.series = SeriesBuffer(self.rec)

    # ----------------------------------------------------------------- setup
    def _static_scene(self) -> None:
        base = str(getattr(self.model, "base_frame", "") or "base")
        self.rec.log("/", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        self.rec.log("world", annotation_context(self.region_names), static=True)
        for entity in SPATIAL:
            self.rec.log(entity, rr.CoordinateFrame(base), static=True)

    def _set_time(self, cycle_index: int, stamp_ns: int) -> None:
        self.rec.set_time("stamp", timestamp=_stamp(stamp_ns))
        self.rec.set_time("cycle", sequence=int(cycle_index))

    # ----------------------------------------------------------------- per cycle
    def add(self, cycle: Cycle, row: Mapping[str, Any], state: RobotState | None) -> None:
        """Record one audited cycle (called in cycle order)."""
        self.n_cycles += 1
        stamp_ns, index = int(cycle.stamp_ns), int(cycle.index)
        violation = row.get("status") == "violation"
        self._set_time(index, stamp_ns)
        self._log_segments(row, state)
        self._log_binding(row, violation)
        self.series.add(index, stamp_ns, row)
        values = None
        if cycle.q is not None and state is not None:
            values = self.model.urdf_joint_values(cycle.q)
        self.robot.add(index, stamp_ns, values)
        if not cycle.event.startswith("cloud"):
            return  # a held cloud (CONTRACT §3): logged at its own cycle, the viewer still shows it
        points = np.asarray(cycle.points, dtype=float).reshape(-1, 3)
        region = np.asarray(cycle.region, dtype=np.int64).reshape(-1)
        for decision in self.selector.push(index, stamp_ns, points, region, violation):
            self._log_cloud(decision)

    def _log_segments(self, row: Mapping[str, Any], state: RobotState | None) -> None:
        if state is None:
            self.rec.log(SEGMENTS, rr.Clear(recursive=False))
            return
        strips = np.stack([np.asarray(state.r_a), np.asarray(state.r_b)], axis=1)
        colors = np.tile(np.array(GREY, dtype=np.uint8), (len(strips), 1))
        binding = row.get("segment")
        if binding in self.segment_labels:
            i = self.segment_labels.index(binding)
            if i < len(colors):
                colors[i] = utilisation_colors(np.array([self._util(row)]))[0]
        labels = self.segment_labels if len(self.segment_labels) == len(strips) else None
        self.rec.log(
            SEGMENTS,
            rr.LineStrips3D(
                strips,  # type: ignore[arg-type]  # (S, 2, 3) float array
                colors=colors,
                radii=SEGMENT_RADIUS,
                labels=labels,
                show_labels=False,
            ),
        )

    @staticmethod
    def _util(row: Mapping[str, Any]) -> float:
        try:
            return float(row.get("utilisation", math.nan))
        except (TypeError, ValueError):
            return math.nan

    def _log_binding(self, row: Mapping[str, Any], violation: bool) -> None:
        human, link = row.get("binding_point_xyz"), row.get("binding_link_xyz")
        if human is None or link is None:
            self.rec.log(BINDING, rr.Clear(recursive=False))
            self._end_violation()
            return
        human = np.asarray(human, dtype=float).reshape(3)
        link = np.asarray(link, dtype=float).reshape(3)
        u = self._util(row)
        label = (
            f"u={_fmt(u)} margin={_fmt(row.get('margin'))} m/s "
            f"{row.get('segment') or ''} -> {row.get('body_region') or ''}"
        ).strip()
        self.rec.log(
            BINDING,
            rr.Arrows3D(
                origins=[link],
                vectors=[human - link],
                colors=utilisation_colors(np.array([u])),
                radii=ARROW_RADIUS,
                labels=[label],
                show_labels=not violation,
            ),
        )
        if violation:
            self.rec.log(
                VIOLATION,
                rr.Arrows3D(
                    origins=[link],
                    vectors=[human - link],
                    colors=[VIOLATION_RED],
                    radii=VIOLATION_RADIUS,
                    labels=[f"VIOLATION {label}"],
                    show_labels=True,
                ),
            )
            self._in_violation = True
        else:
            self._end_violation()

    def _end_violation(self) -> None:
        if self._in_violation:
            self.rec.log(VIOLATION, rr.Clear(recursive=False))
            self._in_violation = False

    def _log_cloud(self, d: CloudDecision) -> None:
        self._set_time(d.cycle, d.stamp_ns)
        if d.points is None:
            self.rec.log(HUMAN, rr.Clear(recursive=False))
            return
        self.n_clouds += 1
        self.rec.log(HUMAN, rr.Points3D(d.points, class_ids=d.region, radii=POINT_RADIUS))

    # ----------------------------------------------------------------- end
    def close(self, result: RecordingResult) -> None:
        """Flush the buffers, log the intervals and notes, write and close the .rrd file."""
        if self._closed:
            return
        self._closed = True
        for decision in self.selector.drain():
            self._log_cloud(decision)
        self.rec.reset_time()
        self.robot.flush()
        self.series.flush()
        self.notes = list(self.robot.notes)
        self._log_events(result)
        focus = first_violation_focus(result)
        write_opening(self.rec, None if focus is None else focus[0], len(result.violations))
        if focus is not None:  # open at the first violation's peak (replaces the default layout)
            self.rec.send_blueprint(default_blueprint(focus), make_active=True, make_default=True)
        self.rec.flush()
        self.rec.disconnect()
        self.size_bytes = self.path.stat().st_size

    def _log_events(self, result: RecordingResult) -> None:
        first = result.info.first_ns
        start = first if first is not None else 0
        for k, v in enumerate(result.violations, 1):
            self.rec.set_time("stamp", timestamp=_stamp(v.start_ns))
            self.rec.log(
                EV_VIOLATIONS,
                rr.TextLog(
                    f"violation {k}: t={v.start_t:.3f}–{v.end_t:.3f} s ({v.n_cycles} cycles), "
                    f"peak utilisation {_fmt(v.peak_utilisation)} at t={v.peak_t:.3f} s, "
                    f"segment {v.segment}, body region {v.body_region}",
                    level=rr.TextLogLevel.WARN,
                ),
            )
            self._mark_interval(k, v, start)
        for u in result.unverifiable:
            self.rec.set_time("stamp", timestamp=_stamp(u.start_ns))
            self.rec.log(
                EV_UNVERIFIABLE,
                rr.TextLog(
                    f"unverifiable t={u.start_t:.3f}–{u.end_t:.3f} s ({u.n_cycles} cycles): {u.reason}",
                    level=rr.TextLogLevel.WARN,
                ),
            )
        self.rec.set_time("stamp", timestamp=_stamp(start))
        counts = result.counts()
        summary = ", ".join(f"{k} {v}" for k, v in counts.items())
        self.rec.log(
            EV_RECORDING,
            rr.TextLog(
                f"{result.name}: exit status {result.exit_status}; {summary}", level=rr.TextLogLevel.INFO
            ),
        )
        for text in result.info.damage:
            self.rec.log(EV_RECORDING, rr.TextLog(f"damage: {text}", level=rr.TextLogLevel.ERROR))
        for text in list(result.assumptions) + self.notes:
            self.rec.log(EV_RECORDING, rr.TextLog(text, level=rr.TextLogLevel.INFO))

    def _mark_interval(self, k: int, v: Any, first_ns: int) -> None:
        """Mark the interval's peak and end on the timeline (its start carries the summary)."""
        for stamp, text in ((peak_stamp_ns(v, first_ns), "peak"), (int(v.end_ns), "end")):
            self.rec.set_time("stamp", timestamp=_stamp(stamp))
            self.rec.log(EV_VIOLATIONS, rr.TextLog(f"violation {k}: {text}", level=rr.TextLogLevel.WARN))

    def abort(self) -> None:
        """Stop writing and remove the unfinished file (the audit failed before `close`)."""
        if self._closed:
            return
        self._closed = True
        try:
            self.rec.disconnect()
        finally:
            self.path.unlink(missing_ok=True)

"""Cycle assembly (CONTRACT §3): one cycle per cloud, at its header stamp.

Joint states are interpolated linearly between the samples on both sides of the stamp (both
within max_state_age, no extrapolation; continuous joints on the circle); the command and the
scaling are held (zero-order hold; the command within max_command_age). Messages arrive in
log-time order, stamps may lag: a cloud waits until the streams have passed its stamp (or
until REORDER_WINDOW_NS of log time has passed), then it is emitted in stamp order. Buffers
are pruned behind the oldest stamp still needed, so memory stays bounded.
"""

from __future__ import annotations

import bisect
import hashlib
import heapq
import math
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field

import numpy as np

from .types import Cycle, Interval

#: How long [ns of log time] a cloud waits for late joint states / commands.
REORDER_WINDOW_NS = 1_000_000_000
#: Samples older than this [ns] behind the newest one are dropped even with no cloud pending.
KEEP_NS = 10_000_000_000


@dataclass
class Sample:
    """A joint sample mapped to model order: stamp [ns], values (n,), velocities (n,) or None."""

    stamp_ns: int
    values: np.ndarray
    velocity: np.ndarray | None = None


class Series:
    """A stamp-sorted buffer of samples with bounded length (see prune).

    Samples arrive in log-time order; a sample stamped at or before the newest stamp so far
    (the clock went back, or two different samples share a stamp) makes the stretch
    [stamp - margin, newest + margin] [ns] suspect: cycles there are unverifiable (see
    `suspect_at`). An exact repeat of the newest sample is dropped. margin None: not tracked.
    """

    def __init__(self, margin: int | None = None) -> None:
        self.stamps: list[int] = []
        self.samples: list[Sample] = []
        self.max_stamp: int | None = None
        self.margin = margin
        self.suspect: list[tuple[int, int, str]] = []

    def add(self, s: Sample) -> None:
        if self.margin is not None and self.max_stamp is not None and s.stamp_ns <= self.max_stamp:
            if self._repeat(s):
                return
            self._mark(s.stamp_ns, self.max_stamp)
        if not self.stamps or s.stamp_ns >= self.stamps[-1]:
            self.stamps.append(s.stamp_ns)
            self.samples.append(s)
        else:
            i = bisect.bisect_right(self.stamps, s.stamp_ns)
            self.stamps.insert(i, s.stamp_ns)
            self.samples.insert(i, s)
        self.max_stamp = s.stamp_ns if self.max_stamp is None else max(self.max_stamp, s.stamp_ns)

    def _repeat(self, s: Sample) -> bool:
        """True when s repeats the newest sample exactly (same stamp, values and velocities)."""
        last = self.samples[-1] if self.samples else None
        if last is None or last.stamp_ns != s.stamp_ns:
            return False
        same_v = (last.velocity is None) == (s.velocity is None) and (
            s.velocity is None or np.array_equal(last.velocity, s.velocity, equal_nan=True)
        )
        return same_v and np.array_equal(last.values, s.values, equal_nan=True)

    def _mark(self, stamp: int, newest: int) -> None:
        assert self.margin is not None
        lo, hi = stamp - self.margin, newest + self.margin
        why = (
            f"stamp {stamp} repeated with different values"
            if stamp == newest
            else f"stamp went back by {(newest - stamp) / 1e9:.3f} s"
        )
        if self.suspect and lo <= self.suspect[-1][1]:
            plo, phi, pwhy = self.suspect[-1]
            self.suspect[-1] = (min(plo, lo), max(phi, hi), pwhy)
        else:
            self.suspect.append((lo, hi, why))

    def suspect_at(self, t: int) -> str | None:
        """Why stamp t [ns] lies in a stretch with non-monotonic stamps, or None."""
        for lo, hi, why in self.suspect:
            if lo <= t <= hi:
                return why
        return None

    def at_or_before(self, t: int) -> Sample | None:
        i = bisect.bisect_right(self.stamps, t)
        return self.samples[i - 1] if i else None

    def after(self, t: int) -> Sample | None:
        i = bisect.bisect_right(self.stamps, t)
        return self.samples[i] if i < len(self.samples) else None

    def prune(self, cutoff: int) -> None:
        """Drop samples stamped before `cutoff`, keeping the last one before it."""
        i = bisect.bisect_left(self.stamps, cutoff) - 1
        if i > 0:
            del self.stamps[:i]
            del self.samples[:i]
        if self.suspect and self.suspect[0][1] < cutoff - KEEP_NS:
            self.suspect = [x for x in self.suspect if x[1] >= cutoff - KEEP_NS]


@dataclass(order=True)
class PendingCloud:
    """A decoded cloud waiting for its neighbours: points in the base frame, regions, counts."""

    stamp_ns: int
    seq: int
    log_time: int = field(compare=False)
    frame_id: str = field(compare=False)
    points: np.ndarray = field(compare=False, repr=False)
    region: np.ndarray = field(compare=False, repr=False)
    n_dropped: int = field(compare=False, default=0)
    n_nonfinite: int = field(compare=False, default=0)
    n_raw: int = field(compare=False, default=0)
    stamp_problem: str = field(compare=False, default="")


def interpolate(a: np.ndarray, b: np.ndarray, w: float, continuous: np.ndarray) -> np.ndarray:
    """(1 - w) a + w b, with continuous joints along the shorter arc of the circle [rad]."""
    with np.errstate(invalid="ignore", over="ignore"):  # inf / NaN states: caught by the caller
        d = b - a
        d = np.where(continuous, (d + math.pi) % (2 * math.pi) - math.pi, d)
        return a + w * d


class CycleAssembler:
    """Turns mapped samples and decoded clouds into Cycles in stamp order."""

    def __init__(
        self,
        safety,
        continuous: Sequence[bool],
        has_command: bool,
        has_scaling: bool,
        state_topic: str = "",
        command_topic: str = "",
    ) -> None:
        self.max_state_age = int(round(safety.max_state_age * 1e9))
        self.max_command_age = int(round(safety.max_command_age * 1e9))
        self.max_cloud_period = int(round(safety.max_cloud_period * 1e9))
        self.continuous = np.asarray(continuous, dtype=bool)
        self.has_command, self.has_scaling = has_command, has_scaling
        self.state_topic, self.command_topic = state_topic, command_topic
        self.states = Series(self.max_state_age)
        self.commands = Series(self.max_command_age)
        self.scaling = Series()
        self.max_cloud_stamp: int | None = None
        self.pending: list[PendingCloud] = []
        self.index = 0
        self.last_emitted: int | None = None
        self.first_cloud: int | None = None
        self.gaps: list[Interval] = []
        self.out_of_order = 0
        self._seq = 0

    # ------------------------------------------------------------------ input

    def add_cloud(self, cloud: PendingCloud) -> None:
        cloud.seq = self._seq
        self._seq += 1
        if self.max_cloud_stamp is not None and cloud.stamp_ns <= self.max_cloud_stamp:
            back = self.max_cloud_stamp - cloud.stamp_ns
            how = f"went back by {back / 1e9:.3f} s" if back else "same stamp twice"
            cloud.stamp_problem = (
                f"cloud stamp not after the previous cloud's ({how}): its time is not trusted"
            )
        else:
            self.max_cloud_stamp = cloud.stamp_ns
        heapq.heappush(self.pending, cloud)

    def ready(self, now_log: int) -> Iterator[Cycle]:
        """Emit every pending cloud whose neighbours are in (or whose wait is over)."""
        while self.pending and self._is_ready(self.pending[0], now_log):
            yield self._emit(heapq.heappop(self.pending))
        self._prune()

    def flush(self) -> Iterator[Cycle]:
        """End of stream: emit everything still pending."""
        while self.pending:
            yield self._emit(heapq.heappop(self.pending))

    def _is_ready(self, c: PendingCloud, now_log: int) -> bool:
        if now_log - c.log_time >= REORDER_WINDOW_NS:
            return True
        s = c.stamp_ns
        if self.states.max_stamp is None or self.states.max_stamp < s + self.max_state_age:
            return False
        if self.has_command and (self.commands.max_stamp is None or self.commands.max_stamp < s):
            return False
        return not self.has_scaling or (self.scaling.max_stamp is not None and self.scaling.max_stamp >= s)

    def _prune(self) -> None:
        lows = [
            x
            for x in (self.pending[0].stamp_ns if self.pending else None, self.last_emitted)
            if x is not None
        ]
        for series, age in (
            (self.states, self.max_state_age),
            (self.commands, self.max_command_age),
            (self.scaling, 0),
        ):
            if series.max_stamp is None:
                continue
            cutoff = series.max_stamp - KEEP_NS
            if lows:
                cutoff = max(cutoff, min(lows) - age - 1) if age else max(cutoff, min(lows) - 1)
            series.prune(cutoff)

    # ------------------------------------------------------------------ output

    def _emit(self, c: PendingCloud) -> Cycle:
        s = c.stamp_ns
        reasons: list[str] = []
        self._track_gap(s)
        q, qd_meas, why = self._state_at(s)
        reasons += why
        qd_cmd = None
        if self.has_command:
            qd_cmd, why = self._command_at(s)
            reasons += why
        elif q is not None and qd_meas is None:
            reasons.append("no measured joint velocity (velocity field empty) and no command topic")
        scaling = self.scaling.at_or_before(s) if self.has_scaling else None
        reasons += self._stamp_problems(c)
        if c.n_raw and not len(c.points) and c.n_nonfinite:
            reasons.append(f"all {c.n_raw} cloud points dropped ({c.n_nonfinite} non-finite)")
        cycle = Cycle(
            index=self.index,
            stamp_ns=s,
            q=q,
            qd_cmd=qd_cmd,
            qd_meas=qd_meas,
            points=c.points,
            region=c.region,
            n_dropped=c.n_dropped,
            delta_applied=float(scaling.values[0]) if scaling is not None else None,
            reason="; ".join(reasons) if reasons else None,
            frame_id=c.frame_id,
        )
        self.index += 1
        return cycle

    def _stamp_problems(self, c: PendingCloud) -> list[str]:
        out = [c.stamp_problem] if c.stamp_problem else []
        for series, topic in ((self.states, self.state_topic), (self.commands, self.command_topic)):
            why = series.suspect_at(c.stamp_ns)
            if why:
                out.append(f"non-monotonic stamps on {topic} near the cloud stamp ({why})")
        return out

    def _track_gap(self, s: int) -> None:
        if self.first_cloud is None:
            self.first_cloud = s
        prev = self.last_emitted
        if prev is not None and s < prev:
            self.out_of_order += 1
            return
        if prev is not None and s - prev > self.max_cloud_period:
            self.gaps.append(Interval(prev, s, f"camera dropout: no cloud for {(s - prev) / 1e9:.2f} s"))
        self.last_emitted = s

    def _state_at(self, s: int) -> tuple[np.ndarray | None, np.ndarray | None, list[str]]:
        before, after = self.states.at_or_before(s), self.states.after(s)
        topic = self.state_topic
        if before is not None and before.stamp_ns == s:
            after = before
        if before is None or after is None:
            side = "before" if before is None else "after"
            return None, None, [f"no joint state on {topic} {side} the cloud stamp (no extrapolation)"]
        age_b, age_a = s - before.stamp_ns, after.stamp_ns - s
        if age_b > self.max_state_age or age_a > self.max_state_age:
            return (
                None,
                None,
                [
                    f"stale joint state on {topic}: {age_b / 1e9:.3f} s before, "
                    f"{age_a / 1e9:.3f} s after the cloud stamp "
                    f"(max_state_age {self.max_state_age / 1e9:.3f} s)"
                ],
            )
        span = after.stamp_ns - before.stamp_ns
        w = age_b / span if span else 0.0
        q = interpolate(before.values, after.values, w, self.continuous)
        if not np.all(np.isfinite(q)):
            return None, None, [f"non-finite joint position on {topic}"]
        qd = None
        if before.velocity is not None and after.velocity is not None:
            with np.errstate(invalid="ignore", over="ignore"):
                qd = before.velocity + w * (after.velocity - before.velocity)
            if not np.all(np.isfinite(qd)):
                return q, None, [f"non-finite measured joint velocity on {topic}"]
        return q, qd, []

    def _command_at(self, s: int) -> tuple[np.ndarray | None, list[str]]:
        cmd, topic = self.commands.at_or_before(s), self.command_topic
        if cmd is None:
            return None, [f"no joint command on {topic} at or before the cloud stamp"]
        age = s - cmd.stamp_ns
        if age > self.max_command_age:
            return None, [
                f"joint command on {topic} too old: {age / 1e9:.3f} s "
                f"(max_command_age {self.max_command_age / 1e9:.3f} s)"
            ]
        if cmd.velocity is None:
            return None, [f"joint command on {topic} has no velocities"]
        if not np.all(np.isfinite(cmd.velocity)):
            return None, [f"non-finite commanded joint velocity on {topic}"]
        return cmd.velocity, []

    def edge_gaps(self, first_ns: int | None, last_ns: int | None) -> list[Interval]:
        """Cloud-less stretches at the start and end of the recording (or all of it)."""
        return edge_gaps(first_ns, last_ns, self.first_cloud, self.last_emitted, self.max_cloud_period)

    # ------------------------------------------------------------------ state

    def fingerprint(self) -> str:
        """A digest of every piece of state that shapes the cycles emitted from now on.

        Two assemblers with equal fingerprints emit the same cycles (up to `index`, which
        counts from each assembler's start) and record the same gaps from the same further
        input: the buffered samples, their stamp-order tracking, the pending clouds in pop
        order, the previous cloud's stamp and the newest cloud stamp. Used to prove that a
        reader started part-way through a log is in the single-pass state at a window edge.
        """
        h = hashlib.blake2b(digest_size=20)
        floor = self.forget_floor()
        for series in (self.states, self.commands, self.scaling):
            _hash_series(h, series, floor)
        for c in sorted(self.pending):  # pop order: (stamp, seq); seq itself is relative
            h.update(
                repr(
                    (
                        c.stamp_ns,
                        c.log_time,
                        c.frame_id,
                        c.n_dropped,
                        c.n_nonfinite,
                        c.n_raw,
                        c.stamp_problem,
                        c.points.dtype.str,
                        c.points.shape,
                        c.region.dtype.str,
                    )
                ).encode()
            )
            h.update(np.ascontiguousarray(c.points).tobytes())
            h.update(np.ascontiguousarray(c.region).tobytes())
        h.update(repr((self.last_emitted, self.max_cloud_stamp)).encode())
        return h.hexdigest()

    def forget_floor(self) -> int | None:
        """Stamp [ns] below which the fingerprint ignores stamp-order stretches (None: none ignored).

        A stretch ending before it only matters to a cloud stamped before it or to a sample
        stamped within a max age of it (see `Series._mark`): the reader of a window checks that
        none such comes after the window's start (else it does not trust the window).
        """
        lows = [
            x
            for x in (self.pending[0].stamp_ns if self.pending else None, self.last_emitted)
            if x is not None
        ]
        return min(lows) - REORDER_WINDOW_NS if lows else None


def _hash_series(h: hashlib._Hash, series: Series, floor: int | None) -> None:
    suspect = [x for x in series.suspect if floor is None or x[1] >= floor]
    h.update(repr((len(series.stamps), series.max_stamp, suspect)).encode())
    h.update(np.asarray(series.stamps, dtype=np.int64).tobytes())
    for s in series.samples:
        h.update(
            repr(
                (
                    s.stamp_ns,
                    s.values.dtype.str,
                    s.values.shape,
                    None if s.velocity is None else (s.velocity.dtype.str, s.velocity.shape),
                )
            ).encode()
        )
        h.update(np.ascontiguousarray(s.values).tobytes())
        if s.velocity is not None:
            h.update(np.ascontiguousarray(s.velocity).tobytes())


def edge_gaps(
    first_ns: int | None,
    last_ns: int | None,
    first_cloud: int | None,
    last_cloud: int | None,
    max_cloud_period: int,
) -> list[Interval]:
    """Cloud-less stretches [ns] at the start and end of a recording (or all of it).

    first_ns / last_ns: the recording's first and last stamps; first_cloud: the first emitted
    cloud's stamp (None: no cloud); last_cloud: the last in-order emitted cloud's stamp.
    """
    if first_ns is None or last_ns is None:
        return []
    if first_cloud is None:
        return [Interval(first_ns, last_ns, "no cloud in the recording")]
    out = []
    if first_cloud - first_ns > max_cloud_period:
        out.append(
            Interval(
                first_ns,
                first_cloud,
                f"no cloud for {(first_cloud - first_ns) / 1e9:.2f} s at the start of the recording",
            )
        )
    if last_cloud is not None and last_ns - last_cloud > max_cloud_period:
        out.append(
            Interval(
                last_cloud,
                last_ns,
                f"no cloud for {(last_ns - last_cloud) / 1e9:.2f} s at the end of the recording",
            )
        )
    return out

"""Cycle assembly (CONTRACT §3): one cycle per control instant, from the first cloud on.

An instant is a distinct stamp of a cloud, joint-command or joint-state message (messages
sharing a stamp make one instant; `event` says which streams have one there). At each instant
the cloud is held (the latest at or before it, zero-order hold, unverifiable when older than
max_cloud_period), the joint states are interpolated linearly between the samples on both sides
(each joint from its own messages, both within max_state_age, no extrapolation; continuous
joints on the circle), the command and the scaling are held (the command within
max_command_age). Messages arrive in log-time order and stamps may lag: an instant waits until
every stream has passed its stamp (or until REORDER_WINDOW_NS of log time has passed), then it
is emitted in stamp order. Buffers are pruned behind the oldest stamp still needed, so memory
stays bounded.

    stamps:   cloud c0 ........ cloud c1 ................................ cloud c2
    commands:   |  x  x  x  x  x  |  x  x  x  x  x  x  x  x  x  x  x  x  x  |
    held cloud: c0 c0 c0 c0 c0 c0 c1 c1 c1 c1 c1 ! ! ! ! ! ! ! ! ! ! ! ! ! c2
                                  c1 + max_cloud_period ^ from here "cloud too old"
"""

from __future__ import annotations

import hashlib
import heapq
from collections.abc import Iterator, Sequence

import numpy as np

from ..config import SafetyConfig
from .digest import hash_cloud, hash_series
from .eye_in_hand import LinkPoses, place_held
from .series import KEEP_NS, CloudBuffer, JointStates, PendingCloud, Sample, Series, all_finite, interpolate
from .types import Cycle, Interval

__all__ = [
    "KEEP_NS",
    "REORDER_WINDOW_NS",
    "CycleAssembler",
    "PendingCloud",
    "Sample",
    "Series",
    "edge_gaps",
    "interpolate",
]

#: How long [ns of log time] an instant waits for late clouds, joint states and commands.
REORDER_WINDOW_NS = 1_000_000_000
#: Event bits of an instant, in the order of the `event` column.
CLOUD, COMMAND, STATE = 1, 2, 4
EVENT_NAMES = ((CLOUD, "cloud"), (COMMAND, "command"), (STATE, "state"))


def event_name(flags: int) -> str:
    """'cloud', 'command', 'state' joined by '+' for the bits set in flags."""
    return "+".join(name for bit, name in EVENT_NAMES if flags & bit)


#: event_name of every combination of the bits (one lookup per cycle)
EVENTS = tuple(event_name(flags) for flags in range((CLOUD | COMMAND | STATE) + 1))


class CycleAssembler:
    """Turns mapped samples and decoded clouds into Cycles in stamp order.

    add_cloud / add_state / add_command make instants (cycles); samples added straight to
    `states`, `commands` or `scaling` are only interpolated or held, they make no cycle.
    """

    def __init__(
        self,
        safety: SafetyConfig,
        continuous: Sequence[bool],
        has_command: bool,
        has_scaling: bool,
        state_topic: str = "",
        command_topic: str = "",
        joint_names: Sequence[str] = (),
        link_poses: LinkPoses | None = None,
    ) -> None:
        self.max_state_age = int(round(safety.max_state_age * 1e9))
        self.max_command_age = int(round(safety.max_command_age * 1e9))
        self.max_cloud_period = int(round(safety.max_cloud_period * 1e9))
        self.continuous = np.asarray(continuous, dtype=bool)
        self.n_joints = len(self.continuous)
        self.has_command, self.has_scaling = has_command, has_scaling
        self.link_poses = link_poses  # places clouds of a moving link at their stamps
        self.state_topic, self.command_topic = state_topic, command_topic
        self.states = JointStates(self.max_state_age, self.continuous, joint_names, state_topic)
        self.commands = Series(self.max_command_age)
        self.scaling = Series()
        self.clouds = CloudBuffer()
        self.max_cloud_stamp: int | None = None
        self.pending: dict[int, list[int]] = {}  # stamp -> [event bits, log time of first message]
        self._heap: list[int] = []
        self.index = 0
        self.last_emitted: int | None = None  # stamp of the last in-order cloud instant emitted
        self.last_cycle: int | None = None  # stamp of the last cycle emitted
        self.first_cloud: int | None = None
        self.before_first_cloud = 0  # instants before the first cloud (not audited)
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
        self.clouds.add(cloud)
        self._instant(cloud.stamp_ns, CLOUD, cloud.log_time)

    def add_state(self, sample: Sample, log_time: int) -> None:
        """A joint-state message [stamp ns] read at log_time [ns]: a cycle at its stamp."""
        self.states.add(sample)
        self._instant(sample.stamp_ns, STATE, log_time)

    def add_command(self, sample: Sample, log_time: int) -> None:
        """A joint-command message [stamp ns] read at log_time [ns]: a cycle at its stamp."""
        self.commands.add(sample)
        self._instant(sample.stamp_ns, COMMAND, log_time)

    def _instant(self, stamp: int, bit: int, log_time: int) -> None:
        have = self.pending.get(stamp)
        if have is None:
            self.pending[stamp] = [bit, log_time]
            heapq.heappush(self._heap, stamp)
        else:
            have[0] |= bit

    def ready(self, now_log: int) -> Iterator[Cycle]:
        """Emit every pending instant whose neighbours are in (or whose wait is over)."""
        while self._heap and self._is_ready(self._heap[0], now_log):
            cycle = self._pop()
            if cycle is not None:
                yield cycle
        self._prune()

    def flush(self) -> Iterator[Cycle]:
        """End of stream: emit everything still pending."""
        while self._heap:
            cycle = self._pop()
            if cycle is not None:
                yield cycle

    def _pop(self) -> Cycle | None:
        s = heapq.heappop(self._heap)
        flags, _ = self.pending.pop(s)
        return self._emit(s, flags)

    def _is_ready(self, s: int, now_log: int) -> bool:
        if now_log - self.pending[s][1] >= REORDER_WINDOW_NS:
            return True
        keys = self.clouds.keys  # its max_stamp: the last key's stamp
        if not keys or keys[-1][0] < s:
            return False  # a late cloud stamped at or before s may still come
        newest_state = self.states.max_stamp
        if newest_state is None or newest_state < s + self.max_state_age:
            return False
        if self.has_command and (self.commands.max_stamp is None or self.commands.max_stamp < s):
            return False
        return not self.has_scaling or (self.scaling.max_stamp is not None and self.scaling.max_stamp >= s)

    def _lows(self) -> list[int]:
        return [x for x in (self._heap[0] if self._heap else None, self.last_cycle) if x is not None]

    def _prune(self) -> None:
        heap, low = self._heap, self.last_cycle  # low: min(_lows()), None when there is none
        if heap and (low is None or heap[0] < low):
            low = heap[0]
        for g in self.states.groups.values():
            _prune_series(g, self.max_state_age, low)
        _prune_series(self.commands, self.max_command_age, low)
        _prune_series(self.scaling, 0, low)
        keys = self.clouds.keys
        if low is not None and len(keys) > 1 and keys[1][0] < low:  # CloudBuffer.prune drops some
            self.clouds.prune(low)

    # ------------------------------------------------------------------ output

    def _emit(self, s: int, flags: int) -> Cycle | None:
        cloud = self.clouds.held(s)
        late = cloud is None and self.first_cloud is not None and s > self.first_cloud
        if cloud is None and not late:  # before the first cloud: not audited (its length is stated)
            self.before_first_cloud += 1
            return None
        if cloud is None:  # a stamp behind the cycles already emitted, its cloud no longer kept
            cloud = PendingCloud(s, -1, 0, "", np.zeros((0, 3)), np.zeros(0, dtype=np.int64))
            cloud.stamp_problem = "stamp behind the cycles already checked: its held cloud is not known"
        place_held(cloud, self.states, self.n_joints, self.link_poses)  # eye-in-hand: at its stamp
        if flags & CLOUD:
            self._track_gap(s)
        st = self.states.at(s, self.n_joints)
        reasons = self._cloud_problems(cloud, s) + list(st.reasons)
        qd_cmd = None
        if self.has_command:
            qd_cmd, why = self._command_at(s)
            reasons += why
        elif st.q is not None and st.qd is None and not st.reasons:
            reasons.append("no measured joint velocity (velocity field empty) and no command topic")
        scaling = self.scaling.at_or_before(s) if self.has_scaling else None
        reasons += self._stamp_problems(s)
        cycle = Cycle(
            index=self.index,
            stamp_ns=s,
            q=st.q,
            qd_cmd=qd_cmd,
            qd_meas=st.qd,
            points=cloud.points,
            region=cloud.region,
            n_dropped=cloud.n_dropped,
            delta_applied=float(scaling.values[0]) if scaling is not None else None,
            reason="; ".join(reasons) if reasons else None,
            frame_id=cloud.frame_id,
            event=EVENTS[flags],
            cloud_stamp_ns=cloud.stamp_ns,
            cloud_age=(s - cloud.stamp_ns) / 1e9,
        )
        self.index += 1
        self.last_cycle = s if self.last_cycle is None else max(self.last_cycle, s)
        return cycle

    def _cloud_problems(self, c: PendingCloud, s: int) -> list[str]:
        out = []
        age = s - c.stamp_ns
        if age > self.max_cloud_period:
            out.append(
                f"cloud too old: {age / 1e9:.2f} s (max_cloud_period {self.max_cloud_period / 1e9:g} s)"
            )
        out += [p for p in (c.stamp_problem, c.place_problem) if p]
        if c.n_raw and not len(c.points) and c.n_nonfinite:
            out.append(f"all {c.n_raw} cloud points dropped ({c.n_nonfinite} non-finite)")
        return out

    def _stamp_problems(self, s: int) -> list[str]:
        out = []
        for series, topic in ((self.states, self.state_topic), (self.commands, self.command_topic)):
            why = series.suspect_at(s)
            if why:
                out.append(f"non-monotonic stamps on {topic} near the cycle stamp ({why})")
        return out

    def _track_gap(self, s: int) -> None:
        if self.first_cloud is None:
            self.first_cloud = s
        prev = self.last_emitted
        if prev is not None and s < prev:
            self.out_of_order += 1
            return
        if prev is not None and s - prev > self.max_cloud_period:
            self.gaps.append(
                Interval(
                    prev + self.max_cloud_period, s, f"camera dropout: no cloud for {(s - prev) / 1e9:.2f} s"
                )
            )
        self.last_emitted = s

    def _command_at(self, s: int) -> tuple[np.ndarray | None, list[str]]:
        cmd, topic = self.commands.at_or_before(s), self.command_topic
        if cmd is None:
            return None, [f"no joint command on {topic} at or before the cycle stamp"]
        age = s - cmd.stamp_ns
        if age > self.max_command_age:
            return None, [
                f"joint command on {topic} too old: {age / 1e9:.3f} s "
                f"(max_command_age {self.max_command_age / 1e9:.3f} s)"
            ]
        if cmd.velocity is None:
            return None, [f"joint command on {topic} has no velocities"]
        if not all_finite(cmd.velocity):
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
        input: the buffered samples and clouds, their stamp-order tracking, the pending
        instants in pop order, the last cloud and cycle stamps and the newest cloud stamp. Used
        to prove that a reader started part-way through a log is in the single-pass state at a
        window edge.
        """
        h = hashlib.blake2b(digest_size=20)
        floor = self.forget_floor()
        for key in sorted(self.states.groups):
            h.update(repr(key).encode())
            hash_series(h, self.states.groups[key], floor)
        for series in (self.commands, self.scaling):
            hash_series(h, series, floor)
        for c in self.clouds.clouds:  # (stamp, arrival) order; seq itself is relative
            hash_cloud(h, c)
        h.update(repr(sorted((s, f, t) for s, (f, t) in self.pending.items())).encode())
        h.update(repr((self.last_emitted, self.last_cycle, self.max_cloud_stamp)).encode())
        return h.hexdigest()

    def forget_floor(self) -> int | None:
        """Stamp [ns] below which the fingerprint ignores stamp-order stretches (None: none ignored).

        A stretch ending before it only matters to a cycle stamped before it or to a sample
        stamped within a max age of it (see `Series._mark`): the reader of a window checks that
        none such comes after the window's start (else it does not trust the window).
        """
        lows = self._lows()
        return min(lows) - REORDER_WINDOW_NS if lows else None


def _prune_series(series: Series, age: int, low: int | None) -> None:
    """Drop what no pending or later cycle needs: behind the newest sample by KEEP_NS, behind
    `low` (the oldest pending or last emitted cycle stamp [ns]) by `age` [ns] (see prune)."""
    newest = series.max_stamp
    if newest is None:
        return
    cutoff = newest - KEEP_NS
    if low is not None:
        need = low - age - 1 if age else low - 1
        if need > cutoff:
            cutoff = need
    if series.prunable(cutoff):  # the common case, nothing to drop, costs no prune call
        series.prune(cutoff)


def edge_gaps(
    first_ns: int | None,
    last_ns: int | None,
    first_cloud: int | None,
    last_cloud: int | None,
    max_cloud_period: int,
) -> list[Interval]:
    """Cloud-less stretches [ns] at the start and end of a recording (or all of it).

    first_ns / last_ns: the recording's first and last stamps; first_cloud: the first emitted
    cloud's stamp (None: no cloud); last_cloud: the last in-order emitted cloud's stamp. The
    stretch at the end starts max_cloud_period after the last cloud (a cloud is held that long).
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
                last_cloud + max_cloud_period,
                last_ns,
                f"no cloud for {(last_ns - last_cloud) / 1e9:.2f} s at the end of the recording",
            )
        )
    return out

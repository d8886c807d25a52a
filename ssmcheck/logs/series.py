"""Stamp-sorted sample buffers for the cycle timeline (CONTRACT §3).

Series: one stream's samples (commands, scaling, one joint group's states); JointStates: the
joint states of one topic, merged from messages that name different joints (an arm and its
gripper published separately), each joint interpolated from its own messages; CloudBuffer: the
decoded clouds a cycle can hold (zero-order hold).
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from .eye_in_hand import LinkFrame

#: Samples older than this [ns] behind the newest one are dropped even with no cycle pending.
KEEP_NS = 10_000_000_000


@dataclass
class Sample:
    """A joint sample mapped to model order: stamp [ns], values (n,), velocities (n,) or None.

    joints: the model joint indices the message carries (fixed joints included); None: all.
    """

    stamp_ns: int
    values: np.ndarray
    velocity: np.ndarray | None = None
    joints: tuple[int, ...] | None = None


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

    def add(self, s: Sample) -> bool:
        """Buffer s; False when it exactly repeats the newest sample (dropped)."""
        if self.margin is not None and self.max_stamp is not None and s.stamp_ns <= self.max_stamp:
            if self._repeat(s):
                return False
            self._mark(s.stamp_ns, self.max_stamp)
        if not self.stamps or s.stamp_ns >= self.stamps[-1]:
            self.stamps.append(s.stamp_ns)
            self.samples.append(s)
        else:
            i = bisect.bisect_right(self.stamps, s.stamp_ns)
            self.stamps.insert(i, s.stamp_ns)
            self.samples.insert(i, s)
        self.max_stamp = s.stamp_ns if self.max_stamp is None else max(self.max_stamp, s.stamp_ns)
        return True

    def _repeat(self, s: Sample) -> bool:
        """True when s repeats the newest sample exactly (same stamp, values and velocities)."""
        last = self.samples[-1] if self.samples else None
        if last is None or last.stamp_ns != s.stamp_ns:
            return False
        if last.velocity is None or s.velocity is None:
            same_v = last.velocity is None and s.velocity is None
        else:
            same_v = np.array_equal(last.velocity, s.velocity, equal_nan=True)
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

    def prunable(self, cutoff: int) -> bool:
        """Whether prune(cutoff) would change anything (a sample or a suspect stretch to drop)."""
        stamps, suspect = self.stamps, self.suspect
        return (len(stamps) > 1 and stamps[1] < cutoff) or bool(suspect and suspect[0][1] < cutoff - KEEP_NS)

    def prune(self, cutoff: int) -> None:
        """Drop samples stamped before `cutoff`, keeping the last one before it."""
        i = bisect.bisect_left(self.stamps, cutoff) - 1
        if i > 0:
            del self.stamps[:i]
            del self.samples[:i]
        if self.suspect and self.suspect[0][1] < cutoff - KEEP_NS:
            self.suspect = [x for x in self.suspect if x[1] >= cutoff - KEEP_NS]


def all_finite(values: np.ndarray) -> bool:
    """np.all(np.isfinite(values)) of a 1-D array, about ten times faster for a few joints: a
    finite float sum means every term is finite; a non-finite one (NaN, inf, or an overflow of
    finite terms) is decided by numpy."""
    if values.ndim == 1 and math.isfinite(sum(values.tolist())):
        return True
    return bool(np.all(np.isfinite(values)))


def interpolate(a: np.ndarray, b: np.ndarray, w: float, continuous: np.ndarray) -> np.ndarray:
    """(1 - w) a + w b, with continuous joints along the shorter arc of the circle [rad]."""
    with np.errstate(invalid="ignore", over="ignore"):  # inf / NaN states: caught by the caller
        d = b - a
        d = np.where(continuous, (d + math.pi) % (2 * math.pi) - math.pi, d)
        return a + w * d


@dataclass(frozen=True)
class StateAt:
    """The robot at one stamp: q (n,) [rad or m], qd (n,) [rad/s or m/s] or None, and why not."""

    q: np.ndarray | None
    qd: np.ndarray | None
    reasons: tuple[str, ...] = ()


class JointStates:
    """The joint states of one topic, one Series per distinct joint set of its messages.

    Each joint is taken from the group whose newest sample at or before the stamp is the
    latest (its own messages), interpolated between that group's samples on both sides within
    max_state_age [ns] (no extrapolation). Fixed joints ride in every group (same value).
    """

    def __init__(self, max_age: int, continuous: np.ndarray, names: Sequence[str], topic: str) -> None:
        self.max_age, self.continuous, self.topic = max_age, continuous, topic
        self.names = list(names) or [f"joint {i}" for i in range(len(continuous))]
        self.groups: dict[tuple[int, ...], Series] = {}

    def add(self, s: Sample) -> bool:
        key = s.joints if s.joints is not None else tuple(range(len(s.values)))
        series = self.groups.get(key)
        if series is None:
            series = self.groups[key] = Series(self.max_age)
        return series.add(s)

    @property
    def max_stamp(self) -> int | None:
        """The newest stamp [ns] every group has reached (None before any state)."""
        if len(self.groups) == 1:  # one group: its newest stamp
            for g in self.groups.values():
                return g.max_stamp
        stamps = [g.max_stamp for g in self.groups.values()]
        return None if not stamps or None in stamps else min(stamps)  # type: ignore[type-var]

    def series(self) -> list[Series]:
        return list(self.groups.values())

    def suspect_at(self, t: int) -> str | None:
        for g in self.groups.values():
            why = g.suspect_at(t)
            if why:
                return why
        return None

    def prune(self, cutoff: int) -> None:
        for g in self.groups.values():
            g.prune(cutoff)

    def at(self, s: int, n: int) -> StateAt:
        """Positions and measured velocities of n model joints at stamp s [ns]."""
        if len(self.groups) == 1:  # every message names every joint: no merging to do
            ((key, series),) = self.groups.items()
            if len(key) == n and series.at_or_before(s) is not None:
                return self._finite(self._bracket(series, s, None))
        owners = self._owners(s, n)
        missing = [self.names[j] for j in range(n) if owners[j] is None]
        if missing:
            which = f" for {', '.join(missing)}" if len(self.groups) > 1 or len(missing) < n else ""
            return StateAt(
                None,
                None,
                (f"no joint state on {self.topic}{which} before the cycle stamp (no extrapolation)",),
            )
        q, qd = np.full(n, np.nan), np.zeros(n)
        has_qd = True
        several = len({id(o) for o in owners}) > 1
        for key, series in self.groups.items():
            own = [j for j in key if owners[j] is series]
            if not own:
                continue
            part = self._bracket(series, s, own if several else None)
            if part.q is None:
                return part
            q[own] = part.q[own]
            if part.qd is None:
                has_qd = False
            else:
                qd[own] = part.qd[own]
        return self._finite(StateAt(q, qd if has_qd else None))

    def _finite(self, st: StateAt) -> StateAt:
        """st, or why its positions / velocities are not finite."""
        if st.q is None:
            return st
        if not all_finite(st.q):
            return StateAt(None, None, (f"non-finite joint position on {self.topic}",))
        if st.qd is not None and not all_finite(st.qd):
            return StateAt(st.q, None, (f"non-finite measured joint velocity on {self.topic}",))
        return st

    def _owners(self, s: int, n: int) -> list[Series | None]:
        """Per joint, the group whose newest sample at or before s is the latest (None: none)."""
        best: list[Series | None] = [None] * n
        best_t = [-1] * n
        for key, series in self.groups.items():
            b = series.at_or_before(s)
            if b is None:
                continue
            for j in key:
                if j < n and (best[j] is None or b.stamp_ns > best_t[j]):
                    best[j], best_t[j] = series, b.stamp_ns
        return best

    def _bracket(self, series: Series, s: int, own: list[int] | None) -> StateAt:
        before, after = series.at_or_before(s), series.after(s)
        assert before is not None
        which = f" ({', '.join(self.names[j] for j in own)})" if own else ""
        if before.stamp_ns == s:
            after = before
        if after is None:
            return StateAt(
                None,
                None,
                (f"no joint state on {self.topic}{which} after the cycle stamp (no extrapolation)",),
            )
        age_b, age_a = s - before.stamp_ns, after.stamp_ns - s
        if age_b > self.max_age or age_a > self.max_age:
            return StateAt(
                None,
                None,
                (
                    f"stale joint state on {self.topic}{which}: {age_b / 1e9:.3f} s before, "
                    f"{age_a / 1e9:.3f} s after the cycle stamp (max_state_age {self.max_age / 1e9:.3f} s)",
                ),
            )
        span = after.stamp_ns - before.stamp_ns
        w = age_b / span if span else 0.0
        q = before.values if w == 0.0 else interpolate(before.values, after.values, w, self.continuous)
        qd = None
        if before.velocity is not None and after.velocity is not None:
            if w == 0.0:
                qd = before.velocity
            else:
                with np.errstate(invalid="ignore", over="ignore"):
                    qd = before.velocity + w * (after.velocity - before.velocity)
        return StateAt(q, qd)


@dataclass(order=True)
class PendingCloud:
    """A decoded cloud: points in the base frame [m], regions, counts; held by later cycles.

    link: not None while the points are in a moving link's frame (eye_in_hand.place_held).
    """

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
    link: LinkFrame | None = field(compare=False, default=None)  # points in a moving link's frame
    place_problem: str = field(compare=False, default="")  # why a moving link's cloud is not placed


class CloudBuffer:
    """Decoded clouds in (stamp, arrival) order; the held cloud of a stamp is the latest at or before it."""

    def __init__(self) -> None:
        self.keys: list[tuple[int, int]] = []
        self.clouds: list[PendingCloud] = []

    def add(self, c: PendingCloud) -> None:
        i = bisect.bisect_right(self.keys, (c.stamp_ns, c.seq))
        self.keys.insert(i, (c.stamp_ns, c.seq))
        self.clouds.insert(i, c)

    @property
    def max_stamp(self) -> int | None:
        return self.keys[-1][0] if self.keys else None

    def held(self, t: int) -> PendingCloud | None:
        """The latest cloud stamped at or before t [ns] (the last to arrive among equal stamps)."""
        i = bisect.bisect_right(self.keys, (t, math.inf))
        return self.clouds[i - 1] if i else None

    def prune(self, cutoff: int) -> None:
        """Drop clouds stamped before `cutoff` [ns], keeping the last one before it (still held)."""
        i = bisect.bisect_left(self.keys, (cutoff, -1)) - 1
        if i > 0:
            del self.keys[:i]
            del self.clouds[:i]

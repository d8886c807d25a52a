"""Which human clouds a recording keeps, and how many of their points.

Full clouds (every point) are kept for every cycle within `window_ns` of a violating cycle,
before or after it. Elsewhere a cloud is kept every `cloud_every`-th cycle and subsampled to
at most `max_points` points. The audit hands cycles over in order, so clouds wait in a
look-ahead buffer of `window_ns` until a later violation can no longer reach them.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np

#: Default look-back / look-ahead around a violating cycle [ns] (1 s).
DEFAULT_WINDOW_NS = 1_000_000_000
#: With cloud_every=None, every cycle keeps its cloud up to this many cycles, then 1 in AUTO_EVERY.
AUTO_FULL_CYCLES = 3000
AUTO_EVERY = 10


def subsample(n: int, max_points: int | None) -> np.ndarray | None:
    """Indices of at most `max_points` of `n` points, evenly strided (deterministic, no RNG).

    None when every point is kept.
    """
    if max_points is None or n <= max_points:
        return None
    if max_points <= 0:
        return np.zeros(0, dtype=np.int64)
    return (np.arange(max_points, dtype=np.int64) * n) // max_points


@dataclass
class PendingCloud:
    """A cloud waiting for its decision: cycle index, stamp [ns], points (P, 3) [m], region (P,)."""

    cycle: int
    stamp_ns: int
    points: np.ndarray
    region: np.ndarray
    near_violation: bool = False


@dataclass(frozen=True)
class CloudDecision:
    """What to log for one cycle: the points [m] and region ids, or None (cloud decimated)."""

    cycle: int
    stamp_ns: int
    points: np.ndarray | None
    region: np.ndarray | None
    full: bool


class CloudSelector:
    """Decides per cycle between full, decimated/subsampled, or skipped clouds.

    cloud_every: keep every N-th cycle's cloud away from violations (None: auto, see
    AUTO_FULL_CYCLES). max_points: at most N points per cloud away from violations (None: all).
    """

    def __init__(
        self,
        cloud_every: int | None = None,
        max_points: int | None = None,
        window_ns: int = DEFAULT_WINDOW_NS,
    ) -> None:
        if cloud_every is not None and cloud_every < 1:
            raise ValueError("cloud_every must be >= 1")
        if max_points is not None and max_points < 1:
            raise ValueError("max_points must be >= 1")
        self.cloud_every = cloud_every
        self.max_points = max_points
        self.window_ns = int(window_ns)
        self._pending: deque[PendingCloud] = deque()
        self._last_violation_ns: int | None = None
        self._seen = 0

    def push(
        self, cycle: int, stamp_ns: int, points: np.ndarray, region: np.ndarray, violation: bool
    ) -> Iterator[CloudDecision]:
        """Add one cycle's cloud; yield the decisions that became final."""
        stamp_ns = int(stamp_ns)
        if violation:
            for p in self._pending:
                if p.stamp_ns >= stamp_ns - self.window_ns:
                    p.near_violation = True
            self._last_violation_ns = stamp_ns
        near = self._last_violation_ns is not None and stamp_ns - self._last_violation_ns <= self.window_ns
        self._pending.append(PendingCloud(cycle, stamp_ns, points, region, near))
        while self._pending and self._pending[0].stamp_ns < stamp_ns - self.window_ns:
            yield self._decide(self._pending.popleft())

    def drain(self) -> Iterator[CloudDecision]:
        """Yield the decisions of every cloud still waiting (at the end of the recording)."""
        while self._pending:
            yield self._decide(self._pending.popleft())

    def _every(self) -> int:
        if self.cloud_every is not None:
            return self.cloud_every
        return 1 if self._seen < AUTO_FULL_CYCLES else AUTO_EVERY

    def _decide(self, p: PendingCloud) -> CloudDecision:
        every = self._every()
        ordinal = self._seen
        self._seen += 1
        if p.near_violation:
            return CloudDecision(p.cycle, p.stamp_ns, p.points, p.region, True)
        if ordinal % every:
            return CloudDecision(p.cycle, p.stamp_ns, None, None, False)
        idx = subsample(len(p.points), self.max_points)
        if idx is None:
            return CloudDecision(p.cycle, p.stamp_ns, p.points, p.region, True)
        return CloudDecision(p.cycle, p.stamp_ns, p.points[idx], p.region[idx], False)

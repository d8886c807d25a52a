"""Motion plausibility of the measured joint states (CONTRACT §3), streaming and pure numpy.

A log can be well-formed and still lie: a driver that publishes velocity = 0 while the robot
sweeps at 4 rad/s makes every cycle look safe; positions in degrees lie 57 times outside the
joint limits; a joint held in `fixed_joints` may move in the log. MotionChecker sees every
merged joint-state sample (model order) and raises InputError naming joint, time and values:

- velocity vs positions: over every window of WINDOW_NS (>= 3 states), the trapezoid integral
  of qd must match q_end - q_start within max(0.005, 0.2 |q_end - q_start|) [rad or m];
  filtered velocities lagging by a few ms pass, a zero stream on a moving robot does not;
- joint limits: an excess above 1 rad (0.5 m) is an error (with a hint when the values fit
  the limits read as degrees); smaller excesses are returned by finish() as assumptions;
- held joints: a logged value more than 0.01 rad (1 mm) from its fixed_joints value.

PositionVelocity gives the central difference of the positions instead of the published
velocity (`[safety] velocity_from_positions = true`), one sample late. Imports errors only.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import NamedTuple, Protocol

import numpy as np

from ..errors import InputError

#: Length of the velocity-consistency window [ns] and the fewest states it needs.
WINDOW_NS = 100_000_000
MIN_WINDOW_STATES = 3
#: |int qd dt - dq| may reach max(ABS_TOL, REL_TOL * |dq|) [rad or m].
ABS_TOL = 0.005
REL_TOL = 0.2
#: Limit excesses above these are input errors [rad], [m]; smaller ones are assumptions.
GROSS_EXCESS_RAD = 1.0
GROSS_EXCESS_M = 0.5
#: A held joint may differ from its fixed_joints value by this much in the log [rad], [m].
HELD_TOL_RAD = 0.01
HELD_TOL_M = 0.001
#: Excesses below this are rounding, not motion [rad or m].
NEGLIGIBLE = 1e-9


class LimitSource(Protocol):
    """What JointLimits.of reads from a robot model (ssmcheck.robot.RobotModel has it all)."""

    joint_names: tuple[str, ...]
    lower: np.ndarray
    upper: np.ndarray
    prismatic: tuple[bool, ...]
    held_prismatic: frozenset[str]


@dataclass(frozen=True)
class JointLimits:
    """The model's moving joints: names, limits (n,) [rad or m] (+-inf: none), joint kinds.

    held_prismatic: the joints held by fixed_joints that are prismatic (their tolerance is 1 mm).
    """

    names: tuple[str, ...]
    lower: np.ndarray
    upper: np.ndarray
    prismatic: tuple[bool, ...]
    held_prismatic: frozenset[str] = frozenset()

    def subset(self, index: np.ndarray) -> JointLimits:
        """The limits of the joints at `index` (a joint group's own stream)."""
        return JointLimits(
            tuple(self.names[i] for i in index),
            self.lower[index],
            self.upper[index],
            tuple(self.prismatic[i] for i in index),
            self.held_prismatic,
        )

    @classmethod
    def of(cls, model: LimitSource) -> JointLimits:
        """The limits of a robot model (RobotModel: joint_names, lower, upper, prismatic)."""
        return cls(
            tuple(model.joint_names),
            np.asarray(model.lower, dtype=float),
            np.asarray(model.upper, dtype=float),
            tuple(model.prismatic),
            frozenset(model.held_prismatic),
        )


@dataclass(frozen=True)
class LimitExcess:
    """The largest excess of one joint beyond its URDF limit [rad or m], where it happened."""

    excess: float
    value: float
    limit: float
    stamp_ns: int
    unit: str

    def text(self, joint: str) -> str:
        """The verdict's assumption line for this excess."""
        return (
            f"joint {joint} lies outside its URDF limit by up to {self.excess:.4g} {self.unit} "
            f"(value {self.value:.6g} {self.unit}, limit {self.limit:.6g} {self.unit}, at stamp "
            f"{self.stamp_ns / 1e9:.9f} s): positions beyond the limits taken as measured"
        )


def merge_excesses(parts: Sequence[Mapping[str, LimitExcess]]) -> dict[str, LimitExcess]:
    """Per joint the largest excess over several parts (windows); the earliest on a tie."""
    out: dict[str, LimitExcess] = {}
    for part in parts:
        for joint, e in part.items():
            best = out.get(joint)
            if best is None or (e.excess, -e.stamp_ns) > (best.excess, -best.stamp_ns):
                out[joint] = e
    return dict(sorted(out.items()))


class StateWithVelocity(NamedTuple):
    """A joint-state sample: stamp [ns], positions (n,), velocities (n,) or None."""

    stamp_ns: int
    q: np.ndarray
    qd: np.ndarray | None


def wrap_angle(x: np.ndarray) -> np.ndarray:
    """Angles mapped onto [-pi, pi) [rad]."""
    return (x + math.pi) % (2 * math.pi) - math.pi


def central_difference(
    t0_ns: int, q0: np.ndarray, t1_ns: int, q1: np.ndarray, continuous: np.ndarray
) -> np.ndarray:
    """(q1 - q0) / (t1 - t0) [rad/s or m/s], continuous joints on the circle; NaN when t1 <= t0."""
    dq = np.where(continuous, wrap_angle(q1 - q0), q1 - q0)
    dt = (t1_ns - t0_ns) / 1e9
    if not dt > 0:
        return np.full(q0.shape, np.nan)
    return dq / dt


class PositionVelocity:
    """Replaces each sample's velocity by the central difference of its neighbours' positions.

    add() returns the previous sample (its successor is now known); finish() the last one
    (backward difference). A lone sample has no velocity.
    """

    def __init__(self, continuous: Sequence[bool]) -> None:
        self.continuous = np.asarray(continuous, dtype=bool)
        self._prev: tuple[int, np.ndarray] | None = None
        self._cur: tuple[int, np.ndarray] | None = None

    def add(self, stamp_ns: int, q: np.ndarray) -> list[StateWithVelocity]:
        out = []
        if self._cur is not None:
            before = self._prev or self._cur
            t0, q0 = before
            out.append(StateWithVelocity(self._cur[0], self._cur[1], self._qd(t0, q0, stamp_ns, q)))
        self._prev, self._cur = self._cur, (stamp_ns, q)
        return out

    def finish(self) -> list[StateWithVelocity]:
        if self._cur is None:
            return []
        t, q = self._cur
        qd = self._qd(self._prev[0], self._prev[1], t, q) if self._prev is not None else None
        self._prev = self._cur = None
        return [StateWithVelocity(t, q, qd)]

    def _qd(self, t0: int, q0: np.ndarray, t1: int, q1: np.ndarray) -> np.ndarray:
        return central_difference(t0, q0, t1, q1, self.continuous)


F64 = np.dtype(np.float64)


class _Last(NamedTuple):
    """The last state integrated: stamp [ns], q and qd as arrays and as float lists."""

    t: int
    q: np.ndarray
    qd: np.ndarray
    ql: list[float]
    qdl: list[float]


class MotionChecker:
    """The plausibility checks of one joint-state stream (see the module docstring)."""

    def __init__(
        self,
        names: Sequence[str],
        limits: JointLimits | None,
        continuous: Sequence[bool],
        held: Mapping[str, float],
        joint_map: Mapping[str, str],
        topic: str,
        check_velocity: bool = True,
    ) -> None:
        self.names, self.limits, self.topic = tuple(names), limits, topic
        self.continuous = np.asarray(continuous, dtype=bool)
        self.held, self.joint_map = dict(held), dict(joint_map)
        self.check_velocity = check_velocity
        # (t, U, I): cumulative position change and velocity integral per joint, Python floats
        # (the same IEEE operations as numpy's element-wise ones, a few times faster on 7 joints)
        self._window: deque[tuple[int, list[float], list[float]]] = deque()
        self._last: _Last | None = None
        self._any_continuous = bool(self.continuous.any())
        bounds = None if limits is None else (limits.lower.tolist(), limits.upper.tolist())
        # the limits as floats for the quick in-range test (None: NaN limits, numpy only)
        self._bounds = None if bounds is None or any(map(math.isnan, bounds[0] + bounds[1])) else bounds
        self._first_ns: int | None = None
        self._excess: dict[int, tuple[float, float, float, int]] = {}  # joint -> excess, value, limit, t

    # ------------------------------------------------------------------ input
    def add(self, stamp_ns: int, q: np.ndarray, qd: np.ndarray | None, file: str | None = None) -> None:
        """One merged joint-state sample in model order: positions [rad or m], velocities."""
        if self._first_ns is None:
            self._first_ns = stamp_ns
        if self.limits is not None:
            self._check_limits(stamp_ns, q, file)
        if self.check_velocity:
            self._check_velocity(stamp_ns, q, qd, file)

    def check_held(
        self, stamp_ns: int, names: Sequence[str], positions: np.ndarray, file: str | None = None
    ) -> None:
        """Logged values of joints held by fixed_joints must lie within 0.01 rad (1 mm) of it."""
        if not self.held or len(positions) != len(names):
            return
        for name, value in zip(names, positions):
            model_name = self.joint_map.get(name, name)
            if model_name not in self.held or not math.isfinite(value):
                continue
            held = self.held[model_name]
            prismatic = self._is_prismatic(model_name)
            tol = HELD_TOL_M if prismatic else HELD_TOL_RAD
            if abs(value - held) > tol:
                unit = "m" if prismatic else "rad"
                raise InputError(
                    f"joint {model_name} is held at {held:g} {unit} by [robot] fixed_joints, but the "
                    f"log gives {value:.6g} {unit} at {self._when(stamp_ns)} (more than {tol:g} {unit} "
                    "away): the cell configuration contradicts the log",
                    file=file,
                    where=self.topic,
                )

    def excesses(self) -> dict[str, LimitExcess]:
        """The small limit excesses seen, per joint name (the verdict lists them as assumptions)."""
        assert self.limits is not None or not self._excess
        out = {}
        for k, (excess, value, limit, t) in sorted(self._excess.items()):
            unit = "m" if self.limits and self.limits.prismatic[k] else "rad"
            out[self.names[k]] = LimitExcess(excess, value, limit, t, unit)
        return out

    def finish(self) -> list[str]:
        """The small limit excesses seen, one line each, for the verdict's assumptions."""
        return [e.text(joint) for joint, e in self.excesses().items()]

    # ------------------------------------------------------------------ checks
    def _check_limits(self, stamp_ns: int, q: np.ndarray, file: str | None) -> None:
        if self._bounds is not None and _within(q.tolist(), *self._bounds):
            return  # no excess at all (lower <= q <= upper): nothing below would act
        lim = self.limits
        assert lim is not None
        with np.errstate(invalid="ignore"):
            below, above = lim.lower - q, q - lim.upper
        # a non-finite position is no limit excess: the cycles there are unverifiable instead
        excess = np.where(np.isfinite(q), np.fmax(np.fmax(below, above), 0.0), 0.0)
        for k in np.nonzero(excess > NEGLIGIBLE)[0]:
            limit = float(lim.lower[k] if below[k] > 0 else lim.upper[k])
            gross = GROSS_EXCESS_M if lim.prismatic[k] else GROSS_EXCESS_RAD
            if excess[k] > gross:
                raise self._gross(int(k), stamp_ns, q, limit, file)
            best = self._excess.get(int(k))
            if best is None or excess[k] > best[0]:
                self._excess[int(k)] = (float(excess[k]), float(q[k]), limit, stamp_ns)

    def _gross(self, k: int, stamp_ns: int, q: np.ndarray, limit: float, file: str | None) -> InputError:
        lim = self.limits
        assert lim is not None
        unit = "m" if lim.prismatic[k] else "rad"
        revolute = ~np.asarray(lim.prismatic, dtype=bool)
        as_rad = np.where(revolute, np.radians(q), q)
        fits = bool(np.all((as_rad >= lim.lower - 1e-9) & (as_rad <= lim.upper + 1e-9)))
        hint = (
            "; the positions fit the limits when read as degrees: the driver seems to publish "
            "degrees, ROS uses radians"
            if fits and not lim.prismatic[k]
            else ""
        )
        return InputError(
            f"joint {self.names[k]} = {q[k]:.6g} {unit} at {self._when(stamp_ns)} lies "
            f"{abs(q[k] - limit):.4g} {unit} beyond its URDF limit {limit:.6g} {unit} "
            f"[{lim.lower[k]:.6g}, {lim.upper[k]:.6g}]{hint}",
            file=file,
            where=self.topic,
        )

    def _check_velocity(self, t: int, q: np.ndarray, qd: np.ndarray | None, file: str | None) -> None:
        if qd is None:
            self._restart()
            return
        ql, qdl = q.tolist(), qd.tolist()
        # a finite sum means every term finite; else (a NaN, an inf or an overflow) check each
        if not math.isfinite(sum(ql) + sum(qdl)) and not all(map(math.isfinite, ql + qdl)):
            self._restart()  # nothing to integrate across: start over
            return
        last = self._last
        if last is not None and t == last.t:
            return  # a repeated stamp adds no time to integrate over
        if last is None or t < last.t:
            self._window.clear()
            U, I = q.astype(float).tolist(), [0.0] * len(ql)
            self._last = _Last(t, q, qd, ql, qdl)
        else:
            self._last = now = _Last(t, q, qd, ql, qdl)
            U, I = self._step(now, last)
        window = self._window
        window.append((t, U, I))
        while t - window[0][0] > WINDOW_NS:
            window.popleft()
        if len(window) >= MIN_WINDOW_STATES and _disagree(window[0], window[-1]):
            a, b = window[0], window[-1]
            self._compare(
                (a[0], np.array(a[1]), np.array(a[2])), (b[0], np.array(b[1]), np.array(b[2])), file
            )

    def _restart(self) -> None:
        self._window.clear()
        self._last = None

    def _step(self, now: _Last, last: _Last) -> tuple[list[float], list[float]]:
        """The window's next (U, I): U + dq, I + the trapezoid of qd [rad or m]."""
        prev_u, prev_i = self._window[-1][1], self._window[-1][2]
        dt = (now.t - last.t) / 1e9
        numpy = self._any_continuous or now.q.dtype != F64 or now.qd.dtype != F64 or last.qd.dtype != F64
        if numpy or not len(now.ql) == len(last.ql) == len(now.qdl) == len(last.qdl) == len(prev_u):
            dq = np.where(self.continuous, wrap_angle(now.q - last.q), now.q - last.q)
            moved = np.array(prev_u) + dq
            return moved.tolist(), (np.array(prev_i) + 0.5 * (last.qd + now.qd) * dt).tolist()
        # float64, no joint on the circle, one shape: numpy's element-wise operations, on floats
        U = [u + (a - b) for u, a, b in zip(prev_u, now.ql, last.ql)]
        return U, [i + 0.5 * (v0 + v) * dt for i, v0, v in zip(prev_i, last.qdl, now.qdl)]

    def _compare(
        self, a: tuple[int, np.ndarray, np.ndarray], b: tuple[int, np.ndarray, np.ndarray], file: str | None
    ) -> None:
        moved, integral = b[1] - a[1], b[2] - a[2]
        miss = np.abs(integral - moved)
        bad = np.nonzero(miss > np.maximum(ABS_TOL, REL_TOL * np.abs(moved)))[0]
        if not len(bad):
            return
        k = int(bad[np.argmax(miss[bad])])
        name = self.names[k]
        raise InputError(
            f"the measured velocity of joint {name} disagrees with its positions between "
            f"{self._when(a[0])} and {(b[0] - a[0]) / 1e9:.3f} s later: the velocity integrates to "
            f"{integral[k]:.6g}, the position changed by {moved[k]:.6g} (tolerance "
            f"{max(ABS_TOL, REL_TOL * abs(moved[k])):.3g}); if the driver publishes no or wrong "
            "velocities, set [safety] velocity_from_positions = true",
            file=file,
            where=self.topic,
        )

    # ------------------------------------------------------------------ helpers
    def _is_prismatic(self, model_name: str) -> bool:
        return self.limits is not None and model_name in self.limits.held_prismatic

    def _when(self, stamp_ns: int) -> str:
        rel = (stamp_ns - (self._first_ns or stamp_ns)) / 1e9
        return f"t = {rel:.3f} s after the first joint state (stamp {stamp_ns / 1e9:.9f} s)"


def _within(q: list[float], lower: list[float], upper: list[float]) -> bool:
    """True when lower <= q <= upper for every joint (False for a NaN position, or when the
    lengths differ: numpy decides then)."""
    if len(q) != len(lower):
        return False
    for x, lo, hi in zip(q, lower, upper):
        if not lo <= x <= hi:
            return False
    return True


def _disagree(a: tuple[int, list[float], list[float]], b: tuple[int, list[float], list[float]]) -> bool:
    """True when some joint's |integral - moved| exceeds max(ABS_TOL, REL_TOL |moved|) between
    window entries a and b (MotionChecker._compare's test, on floats; NaN never exceeds)."""
    for ua, ub, ia, ib in zip(a[1], b[1], a[2], b[2]):
        moved = ub - ua
        miss = abs((ib - ia) - moved)
        if miss > ABS_TOL and miss > REL_TOL * abs(moved):
            return True
    return False

"""Scenarios: where the operator is and what they do, as a deterministic function of time.

- ``handover`` (the paper's setting, Lucci et al. Sec. IV): operator and robot face each
  other across a shared workspace; the operator stays for the whole run and repeatedly
  reaches into the shared workspace to take parts, leaning in, with torso sway.
- ``intrusion``: the operator walks up to the cell, reaches in once or twice and walks
  away out of the camera's range (sporadic sharing; empty clouds while away).

Times [s], positions [m] in the robot base frame (robot on a 0.8 m table, floor at -0.8).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from .camera import DepthCamera, Table
from .human import Capsules, Pose, skeleton

SCENARIOS = ("handover", "intrusion")
FLOOR_Z = -0.8
TABLE = Table(z=0.0, x=(-0.5, 0.85), y=(-0.8, 0.8))
STATION = (1.05, 0.0)  # where the operator stands, facing the robot (-x)


def camera(decimation: int = 1) -> DepthCamera:
    """The cell's depth camera: above and behind the robot, looking at the operator."""
    return DepthCamera.looking_at([-1.2, -1.6, 1.4], [1.0, 0.0, 0.3], decimation=decimation)


def _minjerk(x: np.ndarray | float) -> np.ndarray | float:
    x = np.clip(x, 0.0, 1.0)
    return x**3 * (10 - 15 * x + 6 * x**2)


@dataclass(frozen=True)
class Reach:
    """One reach of the right hand: start [s], duration [s], target (3,) [m]."""

    start: float
    duration: float
    target: np.ndarray


def plan_reaches(rng: np.random.Generator, duration: float, first: float = 0.3) -> list[Reach]:
    """Repetitive reaches with jittered period (3.2-4.6 s) and targets in the shared workspace."""
    reaches, t = [], first
    while t < duration + 5.0:
        period = rng.uniform(3.2, 4.6)
        target = np.array([rng.uniform(0.50, 0.68), rng.uniform(-0.18, 0.15), rng.uniform(0.12, 0.30)])
        reaches.append(Reach(t, period * rng.uniform(0.6, 0.75), target))
        t += period
    return reaches


_REST_RIGHT = np.array([0.86, 0.20, 0.06])
_REST_LEFT = np.array([0.86, -0.22, 0.04])


def _right_hand(t: float, reaches: list[Reach]) -> tuple[np.ndarray, float]:
    """Right wrist position and reach progress in [0, 1] at time t."""
    for r in reaches:
        x = (t - r.start) / r.duration
        if 0.0 <= x <= 1.0:
            # out 0-0.35, hold 0.35-0.6 (small hand jitter), back 0.6-1
            k = _minjerk(x / 0.35) if x < 0.35 else (1.0 if x < 0.6 else 1.0 - _minjerk((x - 0.6) / 0.4))
            pos = _REST_RIGHT + k * (r.target - _REST_RIGHT)
            if 0.35 <= x < 0.6:  # jitter faded in and out (sin^2 window): the motion stays continuous
                fade = np.sin(np.pi * (x - 0.35) / 0.25) ** 2
                pos = pos + 0.015 * fade * np.array([np.sin(9 * t), np.cos(7 * t), 0.5 * np.sin(11 * t)])
            return pos, float(k)
    return _REST_RIGHT.copy(), 0.0


def handover_pose(t: float, reaches: list[Reach], root=STATION, heading=np.pi) -> Pose:
    """The operator at the station: reaching with the right hand, working with the left."""
    right, k = _right_hand(t, reaches)
    left = _REST_LEFT + np.array([0.03 * np.sin(2.1 * t), 0.03 * np.sin(1.3 * t), 0.02 * np.sin(3.0 * t)])
    lean = 0.08 + 0.30 * k + 0.03 * np.sin(0.9 * t)
    sway = 0.025 * np.sin(2 * np.pi * t / 3.1)
    return Pose(root=root, heading=heading, lean=lean, sway=sway, hands=np.array([right, left]))


@dataclass(frozen=True)
class Visit:
    """One visit of the intrusion scenario: arrival [s] and stay [s] at the station."""

    arrive: float
    stay: float


WALK_TIME, FAR_X = 2.2, 3.6


def plan_visits(rng: np.random.Generator, duration: float) -> list[Visit]:
    """Visits separated by absences of 1-3 s, each preceded by a walk of WALK_TIME [s]."""
    visits, t = [], WALK_TIME
    while t < duration + 10.0:
        stay = rng.uniform(3.0, 5.0)
        visits.append(Visit(t, stay))
        t += stay + 2 * WALK_TIME + rng.uniform(1.0, 3.0)
    return visits


TURN_TIME, BLEND_TIME = 0.8, 0.5  # turning around [s]; pose blend at arrival / departure [s]


def _turn(x: float, start: float, end: float) -> float:
    """Heading turning smoothly from `start` to `end` [rad] as x goes 0 -> 1."""
    return start + (end - start) * float(_minjerk(x))


def _walk_pose(t: float, rx: float, ry: float, heading: float) -> Pose:
    return Pose(root=(rx, ry), heading=heading, gait=2 * np.pi * 1.8 * t)


def intrusion_pose(t: float, visits: list[Visit], reaches: list[Reach]) -> Pose:
    """Walking in (turning to face the robot), working at the station, walking out (turning away);
    away: at FAR_X, out of the camera's range. The capsule blends at arrival and
    departure are in `HumanMotion.capsules` (poses themselves switch there)."""
    for v in visits:
        if v.arrive - WALK_TIME <= t < v.arrive:  # walking in
            x = float(_minjerk((t - (v.arrive - WALK_TIME)) / WALK_TIME))
            rx = FAR_X + (STATION[0] - FAR_X) * x
            heading = _turn((t - (v.arrive - WALK_TIME)) / TURN_TIME, 0.0, np.pi)
            return _walk_pose(t, rx, STATION[1], heading)
        if v.arrive <= t < v.arrive + v.stay:  # at the station
            return handover_pose(t, reaches)
        if v.arrive + v.stay <= t < v.arrive + v.stay + WALK_TIME:  # walking out
            x = float(_minjerk((t - v.arrive - v.stay) / WALK_TIME))
            rx = STATION[0] + (FAR_X - STATION[0]) * x
            return _walk_pose(t, rx, STATION[1], _turn((t - v.arrive - v.stay) / TURN_TIME, np.pi, 0.0))
    return _walk_pose(t, FAR_X, STATION[1], 0.0)  # away: walking on the spot


class HumanMotion:
    """The operator's pose as a function of time for a scenario and seed."""

    def __init__(self, scenario: str, rng: np.random.Generator, duration: float) -> None:
        if scenario not in SCENARIOS:
            raise ValueError(f"unknown scenario {scenario!r}")
        self.scenario = scenario
        self.visits = plan_visits(rng, duration) if scenario == "intrusion" else []
        first = self.visits[0].arrive + 0.3 if self.visits else 0.3
        self.reaches = plan_reaches(rng, duration, first=first)
        if self.visits:  # one reach per visit, starting shortly after arrival
            self.reaches = [
                Reach(v.arrive + 0.4, min(v.stay - 0.6, r.duration), r.target)
                for v, r in zip(self.visits, self.reaches)
            ]

    def pose(self, t: float) -> Pose:
        """Pose at time t [s]."""
        if self.scenario == "handover":
            return handover_pose(t, self.reaches)
        return intrusion_pose(t, self.visits, self.reaches)

    def capsules(self, t: float) -> Capsules:
        """The operator's capsules at time t [s]: `skeleton(pose(t))`, blended over BLEND_TIME
        after each arrival / departure so that every body point moves continuously."""
        caps = skeleton(self.pose(t), FLOOR_Z)
        for v in self.visits:
            for switch in (v.arrive, v.arrive + v.stay):
                x = (t - switch) / BLEND_TIME
                if 0.0 <= x < 1.0:
                    before = skeleton(intrusion_pose(switch - 1e-9, self.visits, self.reaches), FLOOR_Z)
                    w = float(_minjerk(x))
                    return replace(caps, a=(1 - w) * before.a + w * caps.a, b=(1 - w) * before.b + w * caps.b)
        return caps

    def speed_profile(self, duration: float, dt: float = 0.004) -> tuple[np.ndarray, np.ndarray]:
        """(times (N,) [s], speed bound (N-1,) [m/s]): an upper bound on the speed of every body
        surface point over each interval [t_i, t_i+1], from the capsules' end-point speeds plus
        radius x rotation rate (finite differences, rounded up by 10 %)."""
        ts = np.arange(0.0, duration + 2 * dt, dt)
        caps = [self.capsules(float(t)) for t in ts]
        a, b = np.array([c.a for c in caps]), np.array([c.b for c in caps])
        r = caps[0].radius
        va = np.linalg.norm(np.diff(a, axis=0), axis=2) / dt
        vb = np.linalg.norm(np.diff(b, axis=0), axis=2) / dt
        length = np.maximum(np.linalg.norm(b - a, axis=2)[:-1], 1e-3)
        rot = np.linalg.norm(np.diff(b - a, axis=0), axis=2) / dt / length  # [rad/s] upper bound
        return ts, 1.1 * np.max(np.maximum(va, vb) + r * rot, axis=1)

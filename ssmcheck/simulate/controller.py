"""Online speed-scaling controllers (policies ssm | pfl | mixed) and injectable faults.

On each camera cloud the controller evaluates the engine once and takes the largest delta
its policy allows (delta_ssm, delta_pfl or the combined delta). The delta takes effect
after the reaction delay and holds until the next update, so it must stay safe until the
next cloud is checked. Two margins make that so (the paper's ref. [20] idea):

- the robot state is *predicted* at the next cloud's stamp (the path is known), and
- every human point is moved toward the robot by the distance a human can cover in one
  cloud period (``human_speed`` x period) plus a sensor-noise margin;

and the result is multiplied by ``safety_factor``.

Faults (for the auditor to catch; each is a realistic integration bug):
- ``late``: delta is applied one cloud period later than intended (a buffered queue);
- ``drop``: the controller misses clouds in bursts and holds the last delta meanwhile;
- ``ignore-region``: the controller drops the points of one ISO/TS 15066 body area, the upper
  extremities (upper_arm, lower_arm, hand: a label table that lost their ids);
- ``sign``: the approach direction is computed with the wrong sign (evaluated on -qd).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..criterion import HumanPoints, RobotState, evaluate_cycle

POLICIES = ("ssm", "pfl", "mixed")
FAULTS = ("late", "drop", "ignore-region", "sign")


@dataclass(frozen=True)
class ControllerSettings:
    """policy; fault (None or one of FAULTS); stopping_time T_s [s]; d_min [m];
    reaction_delay [s] from a cloud's stamp to the new delta taking effect; human_speed [m/s];
    noise_margin [m]; safety_factor in (0, 1]; ignored_labels: label ids dropped by the
    ``ignore-region`` fault; drop_every / drop_for [s]: the ``drop`` fault's burst pattern."""

    policy: str = "mixed"
    fault: str | None = None
    stopping_time: float = 0.3
    d_min: float = 0.05
    reaction_delay: float = 0.04
    human_speed: float = 0.8
    noise_margin: float = 0.01
    safety_factor: float = 0.95
    ignored_labels: tuple[int, ...] = (7, 8, 9)
    drop_every: float = 2.0
    drop_for: float = 0.7


def approach_dilation(points: np.ndarray, state: RobotState, margin: float) -> np.ndarray:
    """Move each point toward its nearest robot segment point by `margin` [m] (not past it);
    a negative margin moves it away."""
    if len(points) == 0 or margin == 0:
        return points
    L = state.r_b - state.r_a                                              # (S, 3)
    e = points[None, :, :] - state.r_a[:, None, :]                         # (S, P, 3)
    s = np.clip(np.einsum("spj,sj->sp", e, L) / np.maximum(np.einsum("sj,sj->s", L, L), 1e-12)[:, None], 0, 1)
    diff = e - s[..., None] * L[:, None, :]                                # point - nearest (S, P, 3)
    d2 = np.einsum("spj,spj->sp", diff, diff)
    k = np.argmin(d2, axis=0)
    vec = diff[k, np.arange(len(points))]
    dist = np.sqrt(d2[k, np.arange(len(points))])
    step = np.minimum(margin, np.maximum(dist - 1e-3, 0.0)) if margin > 0 else np.full(len(dist), margin)
    with np.errstate(invalid="ignore", divide="ignore"):
        unit = np.where(dist[:, None] > 0, vec / dist[:, None], 0.0)
    return points - step[:, None] * unit


class Controller:
    """The online controller: δ updates from clouds, with the reaction delay and faults."""

    def __init__(self, settings: ControllerSettings, cloud_period: float) -> None:
        self.s = settings
        self.period = cloud_period
        self.pending: list[tuple[float, float]] = []      # (apply time [s], delta)
        self.delta = 0.0                                   # start at rest until the first cloud

    def missed(self, t: float) -> bool:
        """True when the ``drop`` fault makes the controller miss the cloud stamped t [s]."""
        if self.s.fault != "drop":
            return False
        return (t % self.s.drop_every) >= self.s.drop_every - self.s.drop_for

    def decide(self, state: RobotState, qd_nominal: np.ndarray, humans: HumanPoints,
               labels: np.ndarray) -> float:
        """The policy's delta for the predicted state, nominal velocity and (dilated) cloud."""
        s = self.s
        keep = np.ones(humans.n_points, dtype=bool)
        if s.fault == "ignore-region":
            keep = ~np.isin(labels, s.ignored_labels)
        margin = s.human_speed * self.period + s.noise_margin
        if s.fault == "sign":      # n = (r_s - p)/d: the margin pushes points away, approach <-> recede
            margin = -margin
        pts = approach_dilation(humans.points[keep], state, margin)
        dil = HumanPoints(pts, humans.C[keep], humans.mh_inv[keep], humans.region[keep])
        qd = -qd_nominal if s.fault == "sign" else qd_nominal
        ev = evaluate_cycle(state, qd, dil, s.stopping_time, s.d_min)
        delta = {"ssm": ev.delta_ssm, "pfl": ev.delta_pfl, "mixed": ev.delta}[s.policy]
        return float(min(1.0, max(0.0, delta * s.safety_factor)))

    def schedule(self, stamp: float, delta: float) -> None:
        """Queue delta decided from the cloud stamped `stamp` [s]."""
        late = self.period if self.s.fault == "late" else 0.0
        self.pending.append((stamp + self.s.reaction_delay + late, delta))

    def update(self, t: float) -> bool:
        """Apply every queued delta due at time t [s]; True when the delta changed."""
        changed = False
        while self.pending and self.pending[0][0] <= t + 1e-12:
            self.delta = self.pending.pop(0)[1]
            changed = True
        return changed

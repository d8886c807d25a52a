"""Online speed-scaling controllers (policies ssm | pfl | mixed) and injectable faults.

On each camera cloud (stamp t_k) the controller chooses the delta it commands from
t_k + reaction_delay until the next update. That delta is audited (CONTRACT §3) at every
control tick whose command (or measured velocity, one tick behind it) carries it, each against
the cloud held there: cloud k itself until t_{k+1}, then cloud k+1 until the delta changes, so
every audited instant t_m lies within t_m - t_k <= period + reaction_delay + 3 ticks, the
*horizon* H, of the cloud the delta was decided on. The controller makes the delta safe at
every such instant by construction (it scales at the camera rate, but is safe at the control
rate: the whole horizon is covered, not only the next cloud stamp):

- **robot**: the path is known and delta <= 1, so the path parameter at an audited stamp lies
  in [sigma_k, sigma_k + reaction_delay x (the largest delta in effect or queued) + period +
  4 ticks] (the robot's rate ramps to a new delta over one tick: the measured velocity is
  the rate at the measured position, so it integrates to the positions); the engine is evaluated at ``n_samples`` configurations spread over that range, and
  every human point is also moved by how far a robot segment point can travel between two
  samples (half a spacing, at full speed, +20 %);
- **human**: every point is moved toward the robot by the distance a body point can cover in
  H at the speed bound: the scenario's own maximum body-point speed over [t_k, t_k + H] (from
  the human model, `HumanMotion.speed_profile`), or ``human_speed`` if larger (0 by default;
  ISO 13855's hand speed ISO13855_HAND_SPEED = 2.0 m/s is the choice for a real cell: still
  compliant, but much slower, SSM most: see docs/simulator.md), plus the camera's depth noise
  (3 sigma) and pixel spacing at that point's depth. A pair whose dilated distance is below
  d_min is therefore every pair that *could* be close range on an audited cloud, and the engine
  checks it with pure PFL as well;
- the points are dilated toward each segment separately (one engine call per segment), so the
  distance to every segment shrinks by the full margin, not only to the nearest one;
- whatever the policy, the delta is at most the combined criterion's delta (the one audited);
  it is multiplied by ``safety_factor``;
- the rule is the cell's (``ssmcheck simulate --rule``): the engine is called with the rule
  and its distance budget at cloud_age = H, the oldest cloud an audited instant of this delta
  can hold (the budget only grows with the cloud's age, so every audited instant is covered).

Faults (for the auditor to catch; each is a realistic integration bug):
- ``late``: delta is applied one cloud period later than intended (a buffered queue) and the
  controller does not look ahead (one sample: the robot state at the cloud's own stamp);
- ``drop``: the controller misses clouds in bursts and holds the last delta meanwhile;
- ``ignore-region``: the controller drops the points of one ISO/TS 15066 body area, the upper
  extremities (upper_arm, lower_arm, hand: a label table that lost their ids);
- ``sign``: the approach direction is computed with the wrong sign (evaluated on -qd; the
  margin pushes points away).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..criterion import HumanPoints, RobotState, RuleParams, evaluate_cycle

POLICIES = ("ssm", "pfl", "mixed")
FAULTS = ("late", "drop", "ignore-region", "sign")
ISO13855_HAND_SPEED = 2.0  # [m/s]


@dataclass(frozen=True)
class ControllerSettings:
    """policy; fault (None or one of FAULTS); stopping_time T_s [s]; d_min [m];
    reaction_delay [s] from a cloud's stamp to the new delta taking effect; tick [s]: the
    command period; human_speed [m/s]: a floor under the human speed bound (the run uses the
    scenario's maximum body-point speed over the horizon when larger); n_samples: robot configurations evaluated over
    the horizon; robot_margin_factor: safety factor on the robot's travel between samples;
    safety_factor in (0, 1]; ignored_labels: label ids dropped by the ``ignore-region`` fault;
    drop_every / drop_for [s]: the ``drop`` fault's burst pattern; rule: the cell's rule and
    budget as the audit reads it (None: lucci2020 without budget, the paper's criterion), its
    stopping_time replaced by ``stopping_time``."""

    policy: str = "mixed"
    fault: str | None = None
    stopping_time: float = 0.3
    d_min: float = 0.05
    reaction_delay: float = 0.04
    tick: float = 0.005
    human_speed: float = 0.0
    n_samples: int = 4
    robot_margin_factor: float = 1.2
    safety_factor: float = 0.95
    ignored_labels: tuple[int, ...] = (7, 8, 9)
    drop_every: float = 2.0
    drop_for: float = 0.7
    rule: RuleParams | None = None


def approach_dilation(points: np.ndarray, state: RobotState, margin: np.ndarray | float) -> np.ndarray:
    """Move each point toward its nearest robot segment point by `margin` [m] (scalar or (P,);
    not past it: it stops 1 mm short); a negative margin moves it away."""
    margin = np.broadcast_to(np.asarray(margin, dtype=float), (len(points),))
    if len(points) == 0 or not np.any(margin):
        return points
    L = state.r_b - state.r_a  # (S, 3)
    e = points[None, :, :] - state.r_a[:, None, :]  # (S, P, 3)
    s = np.clip(np.einsum("spj,sj->sp", e, L) / np.maximum(np.einsum("sj,sj->s", L, L), 1e-12)[:, None], 0, 1)
    diff = e - s[..., None] * L[:, None, :]  # point - nearest (S, P, 3)
    d2 = np.einsum("spj,spj->sp", diff, diff)
    k = np.argmin(d2, axis=0)
    vec = diff[k, np.arange(len(points))]
    dist = np.sqrt(d2[k, np.arange(len(points))])
    step = np.where(margin > 0, np.minimum(margin, np.maximum(dist - 1e-3, 0.0)), margin)
    with np.errstate(invalid="ignore", divide="ignore"):
        unit = np.where(dist[:, None] > 0, vec / dist[:, None], 0.0)
    return points - step[:, None] * unit


def segment_state(state: RobotState, j: int) -> RobotState:
    """The one-segment RobotState of segment j."""
    sl = slice(j, j + 1)
    radius = None if state.radius is None else state.radius[sl]
    return RobotState(state.r_a[sl], state.r_b[sl], state.J_a[sl], state.J_b[sl], state.B_inv, radius)


def segment_point_speed(state: RobotState, qd: np.ndarray) -> float:
    """Largest segment end-point speed |J qd| [m/s] (a point between them moves no faster)."""
    return float(
        max(np.linalg.norm(state.J_a @ qd, axis=1).max(), np.linalg.norm(state.J_b @ qd, axis=1).max())
    )


class Controller:
    """The online controller: δ updates from clouds, with the reaction delay and faults."""

    def __init__(self, settings: ControllerSettings, cloud_period: float) -> None:
        self.s = settings
        self.period = cloud_period
        self.pending: list[tuple[float, float]] = []  # (apply time [s], delta)
        self.delta = 0.0  # start at rest until the first cloud

    def missed(self, t: float) -> bool:
        """True when the ``drop`` fault makes the controller miss the cloud stamped t [s]."""
        if self.s.fault != "drop":
            return False
        return (t % self.s.drop_every) >= self.s.drop_every - self.s.drop_for

    def horizon(self) -> float:
        """Longest time [s] from a cloud's stamp to a later audited cloud carrying its delta."""
        return self.period + self.s.reaction_delay + 3 * self.s.tick

    def sigma_range(self, sigma: float) -> tuple[float, float]:
        """Path parameters [nominal s] the robot can reach by an audited stamp of this delta,
        from `sigma` at the cloud's stamp: the delta in effect or queued until it applies, then
        at most full speed; one more tick at full speed because the robot's rate lags the
        command by one tick (it ramps to each new delta, see run.RateRamp)."""
        known = max([self.delta] + [d for _, d in self.pending])
        return sigma, sigma + known * self.s.reaction_delay + self.period + 4 * self.s.tick

    def decide(
        self,
        samples: list[tuple[RobotState, np.ndarray]],
        humans: HumanPoints,
        labels: np.ndarray,
        margin: np.ndarray | float,
    ) -> float:
        """The policy's delta, safe for every (robot state, nominal joint velocity [rad/s]) in
        `samples` with the human points moved toward each segment by `margin` [m] ((P,) or scalar)."""
        s = self.s
        keep = np.ones(humans.n_points, dtype=bool)
        if s.fault == "ignore-region":
            keep = ~np.isin(labels, s.ignored_labels)
        margin = np.broadcast_to(np.asarray(margin, dtype=float), (humans.n_points,))[keep]
        if s.fault == "sign":  # n = (r_s - p)/d: the margin pushes points away, approach <-> recede
            margin = -margin
        pts, C, mh, reg = humans.points[keep], humans.C[keep], humans.mh_inv[keep], humans.region[keep]
        delta = 1.0
        for state, qd_nominal in samples:
            qd = -qd_nominal if s.fault == "sign" else qd_nominal
            for j in range(state.n_segments):
                seg = segment_state(state, j)
                dil = HumanPoints(approach_dilation(pts, seg, margin), C, mh, reg)
                ev = evaluate_cycle(
                    seg, qd, dil, s.stopping_time, s.d_min, rule=s.rule, cloud_age=self.horizon()
                )
                policy = {"ssm": ev.delta_ssm, "pfl": ev.delta_pfl, "mixed": ev.delta}[s.policy]
                delta = min(delta, ev.delta, policy)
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

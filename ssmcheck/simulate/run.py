"""The simulation loop: robot task + operator + camera + online controller -> ROS 2 MCAP.

Deterministic for a seed: every random draw comes from one numpy Generator seeded by it.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from mcap_ros2.writer import Writer

from ..config import load_config
from ..criterion import HumanPoints, RobotState, RuleParams
from ..errors import UsageError
from ..robot import RobotModel
from . import msgs
from .camera import DepthCamera
from .cell import SIM_RULES, STOPPING_TIMES, TOPICS, CellRule, cell_toml, write_cell
from .controller import FAULTS, POLICIES, Controller, ControllerSettings, segment_point_speed
from .scenarios import SCENARIOS, TABLE, HumanMotion, camera
from .tasks import held_value, make_task

START_NS = 1_717_171_717_000_000_000  # stamp of the first message [ns]
CAMERA_LATENCY = 0.025  # cloud stamp -> recorded (log time) [s]


@dataclass(frozen=True)
class SimSpec:
    """What to simulate. duration [s]; state_rate, cloud_rate [Hz]; decimation: camera
    pixel decimation (1 = full 512x424 density); force_scale as in [safety]; rule: the
    criterion of the cell, used both online (the controller) and by the audit (OUT.toml)."""

    scenario: str = "handover"
    policy: str = "mixed"
    seed: int = 0
    duration: float = 10.0
    robot: str = "panda"
    fault: str | None = None
    state_rate: float = 200.0
    cloud_rate: float = 15.0
    decimation: int = 1
    force_scale: float = 1.0
    d_min: float = 0.05
    rule: str = "lucci2020"

    def validate(self) -> None:
        """UsageError for an unknown scenario, policy, robot or fault, or bad numbers."""
        checks = [
            (
                self.scenario in SCENARIOS,
                f"unknown scenario {self.scenario!r} (known: {', '.join(SCENARIOS)})",
            ),
            (self.policy in POLICIES, f"unknown policy {self.policy!r} (known: {', '.join(POLICIES)})"),
            (self.robot in STOPPING_TIMES, f"unknown robot {self.robot!r} (known: panda, ur5)"),
            (
                self.fault is None or self.fault in FAULTS,
                f"unknown fault {self.fault!r} (known: {', '.join(FAULTS)})",
            ),
            (self.rule in SIM_RULES, f"unknown rule {self.rule!r} (known: {', '.join(SIM_RULES)})"),
            (0 < self.duration <= 3600, "duration must lie in (0, 3600] s"),
            (10 <= self.cloud_rate <= 30, "cloud rate must lie in [10, 30] Hz"),
            (self.state_rate >= 100, "joint state rate must be >= 100 Hz"),
            (self.decimation >= 1, "decimation must be >= 1"),
        ]
        for ok, msg in checks:
            if not ok:
                raise UsageError(msg, where="simulate")


@dataclass
class SimSummary:
    """What was written: paths, counts, mean points per non-empty cloud, deltas applied."""

    mcap: Path
    toml: Path
    n_states: int = 0
    n_clouds: int = 0
    n_empty: int = 0
    points_per_cloud: float = 0.0
    deltas: list[float] = field(default_factory=list)


class _Recorder:
    """Collects messages, then writes them in log-time order as `ros2 bag record` does."""

    def __init__(self) -> None:
        self.items: list[tuple[int, int, str, str, dict, int]] = []
        self._n = 0

    def add(self, topic: str, kind: str, msg: dict, stamp_ns: int, log_ns: int | None = None) -> None:
        self._n += 1
        self.items.append((log_ns if log_ns is not None else stamp_ns, self._n, topic, kind, msg, stamp_ns))

    def write(self, path: Path) -> None:
        kinds = {"js": msgs.JOINT_STATE, "pc": msgs.POINT_CLOUD2, "tf": msgs.TF_MESSAGE, "f64": msgs.FLOAT64}
        with open(path, "wb") as fh:
            w = Writer(fh)
            schemas = {k: w.register_msgdef(*v) for k, v in kinds.items()}
            seq: dict[str, int] = {}
            for log_ns, _, topic, kind, msg, _stamp in sorted(self.items, key=lambda x: (x[0], x[1])):
                seq[topic] = seq.get(topic, 0) + 1
                w.write_message(
                    topic, schemas[kind], msg, log_time=log_ns, publish_time=log_ns, sequence=seq[topic]
                )
            w.finish()


@dataclass(frozen=True)
class RateRamp:
    """The path parameter over one tick: the rate [nominal s / s] goes linearly from `rate`
    to `target` (the delta commanded at the tick) in `tick` [s], starting at `sigma` [s]."""

    sigma: float
    rate: float
    target: float
    tick: float

    def sigma_after(self, s: float) -> float:
        """The path parameter s [s] after the tick's start (0 <= s <= tick)."""
        return self.sigma + self.rate * s + 0.5 * (self.target - self.rate) * s * s / self.tick


def _engine_rule(cfg) -> RuleParams | None:
    """The cell's rule as the audit reads it from OUT.toml; None for the paper's criterion
    (lucci2020 without budget: the engine's fast path, bit for bit the same)."""
    rule = cfg.safety.rule
    return None if rule is None or rule.is_paper_default() else rule


def _ns(t: float) -> int:
    return START_NS + int(round(t * 1e9))


def simulate(spec: SimSpec, out: str | Path, progress: Callable[[float], None] | None = None) -> SimSummary:
    """Run the scenario and write OUT.mcap and OUT.toml (the cell to verify it with)."""
    spec.validate()
    out = Path(out)
    if not out.parent.is_dir():
        # not created on the user's behalf: a mistyped directory would silently scatter logs
        raise UsageError(
            f"the output directory {str(out.parent)!r} does not exist (create it first)", file=str(out)
        )
    toml_path = out.with_suffix(".toml")
    rule = CellRule.of(spec.rule, spec.robot)
    comment = (
        f"Cell of {out.name}, written by: ssmcheck simulate -o {out.name} --scenario {spec.scenario} "
        f"--policy {spec.policy} --seed {spec.seed} --duration {spec.duration:g} --robot {spec.robot}"
        + (f" --fault {spec.fault}" if spec.fault else "")
        + (f" --rule {spec.rule}" if spec.rule != "lucci2020" else "")
        + f" --cloud-rate {spec.cloud_rate:g} --decimation {spec.decimation}"
        + "\nThe rule, stopping_time (and reaction_time) are the ones the online controller used."
    )
    write_cell(toml_path, cell_toml(spec.robot, rule, spec.d_min, spec.force_scale, comment))
    cfg = load_config(toml_path)
    model = RobotModel.from_config(cfg)
    sim = _Simulation(spec, cfg, model, rule.stopping_time)
    rec = sim.run(progress)
    rec.write(out)
    return SimSummary(
        out,
        toml_path,
        sim.n_states,
        sim.n_clouds,
        sim.n_empty,
        sim.points / max(1, sim.n_clouds - sim.n_empty),
        sim.deltas,
    )


class _Simulation:
    """State of one run (kept small: the loop is in `run`)."""

    def __init__(self, spec: SimSpec, cfg, model: RobotModel, ts: float) -> None:
        self.spec, self.cfg, self.model = spec, cfg, model
        self.rng = np.random.default_rng(spec.seed)
        self.task = make_task(spec.robot)
        self.motion = HumanMotion(spec.scenario, self.rng, spec.duration)
        self.cam: DepthCamera = camera(spec.decimation)
        self.names = list(model.joint_names)
        self.idx = [self.names.index(n) for n in self.task.joint_names]
        self.held = np.array([held_value(n) for n in self.names])
        self.cloud_period = 1.0 / spec.cloud_rate
        self.ctrl = Controller(
            ControllerSettings(
                policy=spec.policy,
                fault=spec.fault,
                stopping_time=ts,
                d_min=spec.d_min,
                tick=1.0 / spec.state_rate,
                rule=_engine_rule(cfg),
            ),
            self.cloud_period,
        )
        self.speed_t, self.speed = self.motion.speed_profile(spec.duration + 2 * self.ctrl.horizon())
        C, mh = cfg.region_constants()
        lut = np.array([cfg.label_region_index(i) for i in sorted(cfg.labels)])
        self.C, self.mh, self.lut = C, mh, lut
        self.cam_rot, self.cam_pos = self.cam.rotation, self.cam.position
        self.n_states = self.n_clouds = self.n_empty = self.points = 0
        self.deltas: list[float] = []

    def full(self, q_task: np.ndarray) -> np.ndarray:
        """Model-order joint vector from the task's joints (others held)."""
        q = self.held.copy()
        q[self.idx] = q_task
        return q

    def run(self, progress: Callable[[float], None] | None) -> _Recorder:
        rec, spec = _Recorder(), self.spec
        rec.add(
            "/tf_static",
            "tf",
            msgs.tf_message(
                _ns(0.0), self.model.base_frame, "camera", self.cam_pos, self.cam.quaternion_xyzw()
            ),
            _ns(0.0),
        )
        dt = 1.0 / spec.state_rate
        n_ticks = int(round(spec.duration * spec.state_rate))
        # The robot reaches a commanded path rate one tick later, ramping linearly meanwhile:
        # the measured velocity (rate x path tangent, at the measured position) then integrates
        # to the position steps exactly by the trapezoid rule (the plausibility gate's check).
        sigma, rate = 0.0, 0.0
        next_cloud = 0.0137  # clouds are not aligned with ticks
        for i in range(n_ticks + 1):
            t = i * dt
            if self.ctrl.update(t):
                rec.add(TOPICS["scaling"], "f64", msgs.float64(self.ctrl.delta), _ns(t))
                self.deltas.append(self.ctrl.delta)
            q = self.full(self.task.position(sigma))
            tangent = self.full_velocity(sigma)
            qd_cmd = self.ctrl.delta * tangent
            meas = rate * tangent
            meas = meas + self.rng.normal(0.0, 2e-4, len(meas)) * (meas != 0)
            rec.add(TOPICS["joint_states"], "js", msgs.joint_state(_ns(t), self.names, q, meas), _ns(t))
            rec.add(TOPICS["joint_command"], "js", msgs.joint_state(_ns(t), self.names, q, qd_cmd), _ns(t))
            self.n_states += 1
            ramp = RateRamp(sigma, rate, self.ctrl.delta, dt)
            while next_cloud <= t + dt and next_cloud <= spec.duration:
                # a cloud between this tick and the next: the robot where the ramp has it
                self.cloud(rec, next_cloud, ramp.sigma_after(next_cloud - t))
                next_cloud += self.cloud_period
            sigma, rate = ramp.sigma_after(dt), self.ctrl.delta
            if progress is not None and i % 50 == 0:
                progress(min(1.0, t / spec.duration))
        if progress is not None:
            progress(1.0)
        return rec

    def cloud(self, rec: _Recorder, t: float, sigma: float) -> None:
        """Capture, record and (unless missed) feed one cloud to the controller."""
        caps = self.motion.capsules(t)
        pts_cam, labels = self.cam.capture(caps, self.rng, TABLE)
        rec.add(
            TOPICS["human_cloud"],
            "pc",
            msgs.point_cloud(_ns(t), "camera", pts_cam.astype(np.float32), labels),
            _ns(t),
            _ns(t + CAMERA_LATENCY),
        )
        self.n_clouds += 1
        self.n_empty += len(pts_cam) == 0
        self.points += len(pts_cam)
        if self.ctrl.missed(t):
            return
        # the controller sees the float32 points, in the base frame
        pts = pts_cam.astype(np.float32).astype(float) @ self.cam_rot.T + self.cam_pos
        region = self.lut[labels.astype(int)] if len(labels) else np.zeros(0, int)
        humans = HumanPoints(pts, self.C[region], self.mh[region], region)
        samples = self.robot_samples(sigma)
        margin = self.human_margin(t, pts_cam) + self.robot_margin(samples)
        delta = self.ctrl.decide([(st, qd) for _, st, qd in samples], humans, labels, margin)
        self.ctrl.schedule(t, delta)

    def robot_samples(self, sigma: float) -> list[tuple[float, RobotState, np.ndarray]]:
        """(sigma, RobotState, nominal qd) at the configurations the next delta can be audited at
        (only the cloud's own with the ``late`` fault, which does not look ahead)."""
        if self.spec.fault == "late":
            sigmas = np.array([sigma])
        else:
            lo, hi = self.ctrl.sigma_range(sigma)
            sigmas = np.linspace(lo, hi, self.ctrl.s.n_samples)
        states = self.model.states(np.array([self.full(self.task.position(x)) for x in sigmas]))
        return [(float(x), st, self.full_velocity(x)) for x, st in zip(sigmas, states)]

    def robot_margin(self, samples: list[tuple[float, RobotState, np.ndarray]]) -> float:
        """How far [m] a robot segment point can move between a sample and the nearest one (half
        the spacing at full speed, times the controller's robot_margin_factor)."""
        if len(samples) < 2:
            return 0.0
        speed = max(segment_point_speed(st, qd) for _, st, qd in samples)
        half = (samples[1][0] - samples[0][0]) / 2
        return self.ctrl.s.robot_margin_factor * speed * half

    def human_margin(self, t: float, pts_cam: np.ndarray) -> np.ndarray:
        """Per point [m]: the human speed bound over the horizon x the horizon, plus the camera's
        3-sigma depth noise and pixel spacing at the point's depth."""
        h = self.ctrl.horizon()
        window = (self.speed_t[:-1] >= t - 0.01) & (self.speed_t[:-1] <= t + h)
        v_h = max(self.ctrl.s.human_speed, float(self.speed[window].max()) if window.any() else 0.0)
        z = np.abs(pts_cam[:, 2]) if len(pts_cam) else np.zeros(0)
        return v_h * h + self.cam.margin(z)

    def full_velocity(self, sigma: float) -> np.ndarray:
        qd = np.zeros(len(self.names))
        qd[self.idx] = self.task.velocity(sigma)
        return qd

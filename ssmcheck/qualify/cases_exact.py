"""Validation cases with hand-computed numbers: closed-form one- and two-joint arms.

One joint (a point mass m at the end of a link of length L, rotating at omega about z), a human
point at distance h ahead of the tip on its tangent: along the segment v/allowed grows with s
(its derivative has no zero in [0, 1]), so the tip binds and, with B = m L^2 (+ armature, +
payload L^2):

    allowed = h/T_s + C sqrt(L^2/B + m_H^-1),   utilisation = L omega / allowed,
    delta_ssm = min(1, h / (T_s L omega)),       delta_pfl = min(1, C sqrt(L^2/B + m_H^-1) / (L omega)).

Clouds come with every state (50 Hz), so every cycle sits at a known configuration.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path
from typing import NamedTuple

import numpy as np

from .robots import HumanPoint, PlanarArm, cell_toml, region_constant, sampled_utilisation
from .rosgen import LogPlan, stamp_ns, write_log
from .suite import Case, CaseContext, close, expect_exit

T_S = 0.25  # [s]
L1 = 0.5  # [m]
M1 = 2.0  # [kg]
D_MIN = 0.05  # [m]
RATE = 50  # [Hz] states, commands and clouds


@dataclass(frozen=True)
class OneJoint:
    """A one-joint case: the motion, the human point's offset and region, the cell's options."""

    omega: float  # [rad/s]
    h: float = 0.3  # [m] human point ahead of the tip on its tangent
    region: str = "upper_arm"
    label: str = "upper_arm"  # what label 3 maps to ("strictest" allowed)
    contact: str = "quasi-static"
    armature: float = 0.0  # [kg m^2]
    payload: float = 0.0  # [kg] at the tip
    duration: float = 0.5  # [s]
    q0: float = -1.0  # [rad]
    cloud_offset: float = 0.0  # [s] clouds this much after each state (interpolation)
    extra: str = ""

    def inertia(self) -> float:
        """B [kg m^2] by hand: point mass, rotor, payload at the tip."""
        return M1 * L1**2 + self.armature + self.payload * L1**2

    def allowed(self) -> float:
        c, inv_mh = region_constant(self.region, transient=self.contact == "transient")
        return self.h / T_S + c * math.sqrt(L1**2 / self.inertia() + inv_mh)

    def pfl_allowed(self) -> float:
        c, inv_mh = region_constant(self.region, transient=self.contact == "transient")
        return c * math.sqrt(L1**2 / self.inertia() + inv_mh)

    def utilisation(self) -> float:
        """The combined ratio at the tip; closer than d_min also pure PFL (same at every s > 0)."""
        combined = L1 * self.omega / self.allowed()
        return max(combined, L1 * self.omega / self.pfl_allowed()) if self.h < D_MIN else combined


class CaseFiles(NamedTuple):
    """A written case: the log, the cell configuration and the cloud stamps [ns] (as in the CSV)."""

    log: Path
    config: Path
    cloud_stamps: set[str]


def _cell_text(case: OneJoint, arm: PlanarArm) -> str:
    robot_extra = f"armature = [{case.armature!r}]\n" if case.armature else ""
    extra = case.extra
    if case.payload:
        extra += f'\n[robot.payload]\nframe = "tip"\nmass = {case.payload!r}\ncom = [0.0, 0.0, 0.0]\n'
    text = cell_toml(
        urdf="arm.urdf",
        segments=arm.segments,
        labels={3: case.label},
        stopping_time=T_S,
        contact=case.contact,
        extra=extra,
    )
    return text.replace('tool_frame = "tip"\n', 'tool_frame = "tip"\n' + robot_extra)


def write_one_joint(ctx: CaseContext, case: OneJoint) -> CaseFiles:
    """URDF, log and cell of a one-joint case. The human point is h ahead of the tip where the
    tip is at the cloud's own stamp (with cloud_offset, between two joint states)."""
    arm = PlanarArm((L1,), (M1,))
    ctx.write("arm.urdf", arm.urdf())

    def q(t: float) -> np.ndarray:
        return np.array([case.q0 + case.omega * t])

    def cloud(t: float) -> tuple[np.ndarray, np.ndarray]:
        a = q(t)[0]
        tip = L1 * np.array([math.cos(a), math.sin(a), 0.0])
        return (tip + case.h * np.array([-math.sin(a), math.cos(a), 0.0]))[None, :], np.array([3])

    plan = LogPlan(
        joints=["j1"],
        q=q,
        qd=lambda t: np.array([case.omega]),
        cloud=cloud,
        duration=case.duration,
        state_rate=RATE,
        cloud_rate=RATE,
    )
    times = plan.cloud_times()
    if case.cloud_offset:
        times = [t + case.cloud_offset for t in plan.state_times()[:-1]]
        plan = dataclasses.replace(
            plan, skip_cloud=lambda t: True, extra_clouds=[(t, *cloud(t)) for t in times]
        )
    log = write_log(ctx.path("run.mcap"), plan)
    config = ctx.write("cell.toml", _cell_text(case, arm))
    return CaseFiles(log, config, {str(stamp_ns(t)) for t in times})


def check_one_joint(ctx: CaseContext, case: OneJoint, expected_exit: int) -> list[str]:
    """Every cloud cycle's numbers against the hand formulas; exit status."""
    files = write_one_joint(ctx, case)
    stamps = files.cloud_stamps
    run = ctx.verify([files.log], files.config)
    fails = expect_exit(run, expected_exit)
    rows = [r for r in run.rows if r["stamp_ns"] in stamps]
    if len(rows) != len(stamps):
        return fails + [f"{len(rows)} cycles at the {len(stamps)} cloud stamps"]
    u = case.utilisation()
    pfl_ratio = L1 * case.omega / case.pfl_allowed()
    ssm_ratio = T_S * L1 * case.omega / case.h
    for row in rows:
        at = f"cycle at {row['t']} s: "
        fails += close(at + "utilisation", float(row["utilisation"]), u)
        fails += close(at + "delta", float(row["delta"]), min(1.0, 1.0 / u))
        fails += close(at + "delta_ssm", float(row["delta_ssm"]), min(1.0, 1.0 / ssm_ratio))
        fails += close(at + "delta_pfl", float(row["delta_pfl"]), min(1.0, 1.0 / pfl_ratio))
        fails += close(at + "min_distance", float(row["min_distance"]), case.h, absolute=1e-12)
        if float(row["delta"]) > min(1.0, 1.0 / u):
            fails.append(at + "delta above the exact 1/utilisation (not rounded to the safe side)")
        want = "violation" if u > 1 + 1e-9 else "ok"
        if row["status"] != want:
            fails.append(at + f"status {row['status']}, expected {want}")
        if row["segment"] != "link1->tip" or row["body_region"] != case.region:
            fails.append(
                at + f"binding {row['segment']} / {row['body_region']}, expected link1->tip / {case.region}"
            )
    return fails


def _one(name: str, reqs: tuple[str, ...], summary: str, case: OneJoint, code: int) -> Case:
    return Case(name, reqs, summary, lambda ctx: check_one_joint(ctx, case, code))


def check_one_joint_columns(ctx: CaseContext) -> list[str]:
    """Margin, r, utilisation_measured and the cycles table's columns, by hand (omega = 2.9)."""
    case = OneJoint(omega=2.9)
    files = write_one_joint(ctx, case)
    stamps = files.cloud_stamps
    run = ctx.verify([files.log], files.config)
    fails = expect_exit(run, 0)
    wanted = (
        "log t stamp_ns status delta utilisation margin min_distance segment body_region delta_ssm "
        "delta_pfl utilisation_measured delta_applied r n_points n_dropped reason"
    ).split()
    if not run.rows:
        return fails + ["no cycles written"]
    fails += [f"column {c!r} missing from the cycles table" for c in wanted if c not in run.rows[0]]
    row = next(r for r in run.rows if r["stamp_ns"] in stamps)
    fails += close("margin", float(row["margin"]), case.allowed() - L1 * case.omega)
    fails += close("r", float(row["r"]), L1 * case.omega / case.h)
    fails += close("utilisation_measured", float(row["utilisation_measured"]), case.utilisation())
    if row["n_points"] != "1" or row["n_dropped"] != "0":
        fails.append(f"n_points {row['n_points']}, n_dropped {row['n_dropped']}: expected 1 and 0")
    return fails


def _within_sampled(name: str, exact: float, sampled: float) -> list[str]:
    """The tool's exact maximum must lie in [sampled, sampled (1 + 1e-5)]: the grid's maximum is
    a lower bound, O(1/samples^2) below the true one; the tool rounds up by 4e-12 only."""
    if sampled * (1 - 1e-12) <= exact <= sampled * (1 + 1e-5) + 1e-12:
        return []
    return [f"{name} = {exact!r}, outside [{sampled!r}, {sampled * (1 + 1e-5)!r}] (hand formulas on a grid)"]


def check_two_joint(ctx: CaseContext) -> list[str]:
    """A planar 2R arm, two human points in two regions: utilisation against the sampled maximum
    of the hand formulas (the engine's exact maximum must lie in [sampled, sampled (1 + 1e-5)])."""
    arm = PlanarArm((0.4, 0.3), (3.0, 1.5))
    ctx.write("arm.urdf", arm.urdf())
    q0, qd = np.array([0.3, 0.8]), np.array([2.7, -3.3])
    pts = [np.array([0.45, 0.55, 0.05]), np.array([0.1, 0.62, -0.1])]
    labels = np.array([3, 0])
    plan = LogPlan(
        joints=arm.joints,
        q=lambda t: q0 + qd * t,
        qd=lambda t: qd,
        cloud=lambda t: (np.array(pts), labels),
        duration=0.3,
        state_rate=RATE,
        cloud_rate=RATE,
    )
    log = write_log(ctx.path("run.mcap"), plan)
    config = ctx.write(
        "cell.toml",
        cell_toml(urdf="arm.urdf", segments=arm.segments, labels={3: "upper_arm", 0: "skull_forehead"}),
    )
    run = ctx.verify([log], config)
    humans = [
        HumanPoint(p, *region_constant(r)) for p, r in zip(pts, ("upper_arm", "skull_forehead"), strict=True)
    ]
    refs = {
        t: sampled_utilisation(arm, q0 + qd * t, qd, humans, t_s=T_S, d_min=0.05) for t in plan.cloud_times()
    }
    violating = any(ref.combined > 1 + 1e-6 for ref in refs.values())
    fails = expect_exit(run, 1 if violating else 0)
    by_stamp = {r["stamp_ns"]: r for r in run.rows}
    for t, ref in refs.items():
        row = by_stamp.get(str(stamp_ns(t)))
        if row is None:
            fails.append(f"no cycle at t = {t}")
            continue
        fails += _within_sampled(f"t={t}: utilisation", float(row["utilisation"]), ref.combined)
        for col, ratio in (("delta_ssm", ref.ssm), ("delta_pfl", ref.pfl)):
            delta = float(row[col])  # 1 where the ratio is <= 1, else 1/ratio rounded down
            if delta < 1 or ratio > 1:
                fails += _within_sampled(f"t={t}: 1/{col}", 1.0 / delta, ratio)
        fails += close(f"t={t}: min_distance", float(row["min_distance"]), ref.distance, rel=1e-6)
    return fails


CASES = [
    _one(
        "one_joint_compliant",
        (
            "SSM-REQ-001",
            "SSM-REQ-002",
            "SSM-REQ-003",
            "SSM-REQ-005",
            "SSM-REQ-007",
            "SSM-REQ-009",
            "SSM-REQ-010",
            "SSM-REQ-120",
        ),
        "1R point mass, utilisation 0.80 by hand: every number of every cycle, exit 0",
        OneJoint(omega=2.9),
        0,
    ),
    _one(
        "one_joint_violation",
        ("SSM-REQ-001", "SSM-REQ-006", "SSM-REQ-007", "SSM-REQ-121"),
        "1R point mass, utilisation 1.25 by hand: violation, delta 0.8, exit 1",
        OneJoint(omega=1.25 * OneJoint(omega=1).allowed() / L1),
        1,
    ),
    _one(
        "threshold_just_above",
        ("SSM-REQ-006",),
        "utilisation 1 + 1e-8 by hand: a violation (threshold 1 + 1e-9)",
        OneJoint(omega=(1 + 1e-8) * OneJoint(omega=1).allowed() / L1),
        1,
    ),
    _one(
        "threshold_just_below",
        ("SSM-REQ-006",),
        "utilisation 1 + 1e-10 by hand: ok (threshold 1 + 1e-9)",
        OneJoint(omega=(1 + 1e-10) * OneJoint(omega=1).allowed() / L1),
        0,
    ),
    _one(
        "transient_contact",
        ("SSM-REQ-004",),
        "transient contact on upper_arm: F_max doubled, m_H^-1 = 1/3 kg^-1 in the bound",
        OneJoint(omega=4.0, contact="transient"),
        0,
    ),
    _one(
        "transient_face_keeps_quasi_static",
        ("SSM-REQ-004",),
        "transient contact on the face: quasi-static F_max, m_H^-1 = 0",
        OneJoint(omega=2.0, contact="transient", region="face", label="face"),
        0,
    ),
    _one(
        "close_range_pure_pfl",
        ("SSM-REQ-008",),
        "point 3 cm from the tip (d_min 5 cm): pure PFL on the full speed binds",
        OneJoint(omega=1.0, h=0.03),
        0,
    ),
    _one(
        "strictest_label",
        ("SSM-REQ-011",),
        "label 'strictest' with upper_arm, hand and chest configured: the hand's C is used",
        OneJoint(
            omega=2.0, region="hand", label="strictest", extra="\n[body_regions.hand]\n[body_regions.chest]\n"
        ),
        0,
    ),
    _one(
        "armature_by_hand",
        ("SSM-REQ-002", "SSM-REQ-023"),
        "rotor inertia 0.1 kg m^2 added to B: m_R^-1 = L^2/(m L^2 + 0.1)",
        OneJoint(omega=2.5, armature=0.1),
        0,
    ),
    _one(
        "payload_by_hand",
        ("SSM-REQ-002", "SSM-REQ-023"),
        "a 1 kg payload at the tip: B = (m + 1) L^2",
        OneJoint(omega=2.5, payload=1.0),
        0,
    ),
    _one(
        "interpolated_state",
        ("SSM-REQ-030",),
        "clouds 10 ms after each state: q interpolated from both neighbours, exact on a linear motion",
        OneJoint(omega=2.9, cloud_offset=0.01),
        0,
    ),
    Case(
        "one_joint_columns",
        ("SSM-REQ-010", "SSM-REQ-013", "SSM-REQ-014", "SSM-REQ-100"),
        "margin, r (tool metric), utilisation_measured and every cycles column, by hand",
        check_one_joint_columns,
    ),
    Case(
        "two_joint_arm",
        ("SSM-REQ-001", "SSM-REQ-002", "SSM-REQ-003", "SSM-REQ-005", "SSM-REQ-009", "SSM-REQ-015"),
        "planar 2R arm, hand B(q) and Jacobians, two regions: utilisation = max over s of the hand ratio",
        check_two_joint,
    ),
]

"""The assumptions in force for a verdict, in plain words (listed in the verdict and the report)."""

from __future__ import annotations

from typing import TYPE_CHECKING

from ..config import CellConfig
from ..criterion.rules import RuleParams, paper_rule
from ..logs.types import RecordingInfo

if TYPE_CHECKING:
    from ..robot import RobotModel


def assumptions(cfg: CellConfig, model: RobotModel, info: RecordingInfo) -> list[str]:
    """The assumptions in force for this verdict, in plain words."""
    # the model states beams unconditionally; _geometry says what the configuration models
    out = [a for a in model.assumptions if "link thickness is not modelled" not in a]
    s = cfg.safety
    rule = s.rule if s.rule is not None else paper_rule(s.stopping_time)
    if info.velocity_source == "measured":
        out.append("no command topic: the measured joint velocity was checked instead of the commanded one")
    elif info.has_measured_velocity:
        out.append("both the commanded and the measured joint velocity were checked")
    out.append(
        f"contact model: {s.contact}"
        + (
            " (F_max doubled and m_H^-1 added, except skull_forehead and face)"
            if s.contact == "transient"
            else " (m_H^-1 = 0)"
        )
    )
    if s.force_scale != 1.0:
        out.append(f"force_scale = {s.force_scale:g}: every F_max multiplied by it")
    out += _timing(rule)
    out.append(
        f"pairs closer than d_min = {s.d_min:g} m are also checked by pure PFL on the full point speed"
    )
    out += [_human(rule), _geometry(cfg), *rule.assumptions, *_zero_terms(rule)]
    out.append(
        "ISO/TS 15066 force limits only (no pressure limits)"
        if rule.has_pfl
        else f"rule {rule.definition.tag}: no PFL allowance (any approach with d_eff <= 0 violates)"
    )
    if s.velocity_from_positions:
        out.append(
            "velocity_from_positions = true: the measured joint velocity checked is the central "
            "difference of the logged positions, not the published velocity"
        )
    out += [excess.text(joint) for joint, excess in info.limit_excesses.items()]
    if any(v == "strictest" for v in cfg.labels.values()):
        out.append(f"label(s) mapped to 'strictest' use region {cfg.strictest_region()}")
    return list(dict.fromkeys(out))


def _timing(rule: RuleParams) -> list[str]:
    if not rule.definition.iso:
        return [
            f"stopping time T_s = {rule.stopping_time:g} s includes every latency (sensing, processing, reaction)"
        ]
    return [
        f"reaction time T_r = {rule.reaction_time:g} s (sensing, processing, reaction) before the stopping "
        f"time T_s = {rule.stopping_time:g} s (stop signal to standstill); stopping model {rule.stopping} "
        f"(S_s = {rule.k:g} v_r T_s)"
    ]


def _human(rule: RuleParams) -> str:
    """How the human's own motion enters the budget: v_h [m/s] over cloud_age + T_r + T_s."""
    horizon = "cloud_age + T_s" if not rule.definition.iso else "cloud_age + T_r + T_s"
    if rule.human_speed_iso13855:
        return f"human speed v_h per ISO 13855: 2.0 m/s where d <= 0.5 m, else 1.6 m/s, over {horizon}"
    if rule.human_speed_near == 0.0:
        return "human points are taken as static (v_h = 0): their own motion toward the robot is not added"
    return f"human speed v_h = {rule.human_speed_near:g} m/s toward the robot, over {horizon}"


def _geometry(cfg: CellConfig) -> str:
    """Link thickness: capsule radii [m] of the configured segments (derived segments: 0)."""
    radii = cfg.robot.segment_radii or ()
    thick = [r for r in radii if r > 0]
    if not thick:
        return "segments are lines between frame origins (radius 0): link thickness is not modelled"
    n = len(radii)
    rest = "" if len(thick) == n else f"; the other {n - len(thick)} are lines (radius 0)"
    return f"link thickness: {len(thick)} of {n} segments are capsules of radius {min(thick):g} to {max(thick):g} m{rest}"


def _zero_terms(rule: RuleParams) -> list[str]:
    zero = [
        name
        for name, v in (
            ("intrusion distance C_int", rule.intrusion_distance),
            ("sensor uncertainty Z_d", rule.sensor_uncertainty),
            ("robot uncertainty Z_r", rule.robot_uncertainty),
        )
        if v == 0.0
    ]
    return [", ".join(zero) + ": 0 m (not configured)"] if zero else []

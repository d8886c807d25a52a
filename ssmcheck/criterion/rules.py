"""Versioned rule sets and their parameters (CONTRACT §2 [safety], §4 "Rules", "Distance budget").

A rule fixes how the allowed approach speed is built from the distance budget
d_eff(s) = d(s) - radius - Z_d - Z_r - C_int - v_h (cloud_age + T_r + T_s):

- lucci2020@1:          allowed = d_eff / T_s + C sqrt(m_R^-1(n) + m_H^-1)
- iso15066-ssm@1:       allowed = max(d_eff, 0) / (T_r + k T_s)
- iso15066-combined@1:  allowed = max(d_eff, 0) / (T_r + k T_s) + C sqrt(m_R^-1(n) + m_H^-1)

`parse_rule` validates the rule keys of the [safety] table into a frozen `RuleParams`; the
engine reads only RuleParams (and the per-segment radius, RobotState.radius).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from ..errors import ConfigError

#: v_h of "iso13855" [m/s]: 2.0 where the raw distance d(s) <= ISO13855_SPLIT [m], else 1.6.
ISO13855_NEAR = 2.0
ISO13855_FAR = 1.6
ISO13855_SPLIT = 0.5
#: Stopping models: S_s = k v_r T_s.
STOPPING_MODELS = {"constant-speed": 1.0, "linear": 0.5}
#: Keys of [safety] that parse_rule owns.
RULE_KEYS = frozenset(
    {
        "rule",
        "reaction_time",
        "stopping",
        "human_speed",
        "intrusion_distance",
        "sensor_uncertainty",
        "robot_uncertainty",
    }
)


@dataclass(frozen=True)
class SafetyRule:
    """One versioned rule set: id, version, formula, standard clauses, defaults (text)."""

    id: str
    version: int
    formula: str
    clauses: tuple[str, ...]
    defaults: tuple[tuple[str, str], ...]
    has_pfl: bool
    iso: bool

    @property
    def tag(self) -> str:
        """e.g. "iso15066-ssm@1"."""
        return f"{self.id}@{self.version}"


_BUDGET = "d_eff = d - radius - Z_d - Z_r - C_int - v_h (cloud_age + T_r + T_s)"
RULES: dict[str, SafetyRule] = {
    r.id: r
    for r in (
        SafetyRule(
            "lucci2020",
            1,
            "allowed = d_eff / T_s + C sqrt(m_R^-1(n) + m_H^-1), T_r = 0; " + _BUDGET,
            ("Lucci et al., RA-L 2020, eq. (3)", "ISO/TS 15066:2016 Annex A (F_max, k, m_H)"),
            (
                ("human_speed", "0 m/s (a static human, stated as an assumption)"),
                ("reaction_time", "not allowed (T_s includes every latency)"),
                ("stopping", "not allowed"),
                ("intrusion_distance, sensor_uncertainty, robot_uncertainty", "0 m"),
            ),
            True,
            False,
        ),
        SafetyRule(
            "iso15066-ssm",
            1,
            "allowed = max(d_eff, 0) / (T_r + k T_s), k = 1 (constant-speed) or 1/2 (linear); " + _BUDGET,
            ("ISO/TS 15066:2016 5.5.4 (S_p = S_h + S_r + S_s + C + Z_d + Z_r)", "ISO 13855 (v_h)"),
            (
                ("reaction_time", "required (no default)"),
                ("human_speed", "iso13855: 2.0 m/s where d <= 0.5 m, else 1.6 m/s"),
                ("stopping", "constant-speed (k = 1)"),
                ("intrusion_distance, sensor_uncertainty, robot_uncertainty", "0 m"),
            ),
            False,
            True,
        ),
        SafetyRule(
            "iso15066-combined",
            1,
            "allowed = max(d_eff, 0) / (T_r + k T_s) + C sqrt(m_R^-1(n) + m_H^-1); " + _BUDGET,
            (
                "ISO/TS 15066:2016 5.5.4 (SSM) and 5.5.5 / Annex A (PFL)",
                "ISO 13855 (v_h)",
                "Lucci et al., RA-L 2020 (combination)",
            ),
            (
                ("reaction_time", "required (no default)"),
                ("human_speed", "iso13855: 2.0 m/s where d <= 0.5 m, else 1.6 m/s"),
                ("stopping", "constant-speed (k = 1)"),
                ("intrusion_distance, sensor_uncertainty, robot_uncertainty", "0 m"),
            ),
            True,
            True,
        ),
    )
}


@dataclass(frozen=True)
class RuleParams:
    """The resolved rule parameters. Times [s], distances [m], speeds [m/s].

    human_speed_near/far: v_h where the raw d(s) <= split_distance / beyond it (equal for a
    number); human_speed_iso13855 records that the piecewise ISO 13855 value is in force.
    """

    rule: str = "lucci2020"
    stopping_time: float = 1.0
    reaction_time: float = 0.0
    stopping: str = "constant-speed"
    human_speed_near: float = 0.0
    human_speed_far: float = 0.0
    human_speed_iso13855: bool = False
    intrusion_distance: float = 0.0
    sensor_uncertainty: float = 0.0
    robot_uncertainty: float = 0.0
    split_distance: float = ISO13855_SPLIT
    assumptions: tuple[str, ...] = ()

    @property
    def definition(self) -> SafetyRule:
        return RULES[self.rule]

    @property
    def k(self) -> float:
        """Stopping-model factor: S_s = k v_r T_s (1 for lucci2020)."""
        return STOPPING_MODELS[self.stopping]

    @property
    def ssm_time(self) -> float:
        """Denominator of the SSM term [s]: T_s (lucci2020) or T_r + k T_s (iso rules)."""
        if self.rule == "lucci2020":
            return self.stopping_time
        return self.reaction_time + self.k * self.stopping_time

    @property
    def has_pfl(self) -> bool:
        return self.definition.has_pfl

    @property
    def piecewise(self) -> bool:
        """True when v_h differs on the two sides of the split distance."""
        return self.human_speed_near != self.human_speed_far

    def static_budget(self) -> float:
        """Z_d + Z_r + C_int [m]: the part of the budget shared by every pair."""
        return self.sensor_uncertainty + self.robot_uncertainty + self.intrusion_distance

    def horizon(self, cloud_age: float) -> float:
        """cloud_age + T_r + T_s [s]: how long the human may move toward the robot."""
        return cloud_age + self.reaction_time + self.stopping_time

    def budget(self, radius: float, cloud_age: float, near: bool) -> float:
        """d - d_eff [m] for a segment radius, at a raw distance <= split (near) or beyond it."""
        v_h = self.human_speed_near if near else self.human_speed_far
        return radius + self.static_budget() + v_h * self.horizon(cloud_age)

    def is_paper_default(self) -> bool:
        """lucci2020 with no budget term: the engine's original criterion exactly."""
        return (
            self.rule == "lucci2020"
            and self.human_speed_near == 0.0
            and self.human_speed_far == 0.0
            and self.static_budget() == 0.0
        )

    def resolved(self) -> dict[str, Any]:
        """The parameters as plain values (for the verdict's resolved configuration)."""
        return {
            "rule": self.definition.tag,
            "reaction_time": self.reaction_time,
            "stopping": self.stopping,
            "human_speed": "iso13855" if self.human_speed_iso13855 else self.human_speed_near,
            "intrusion_distance": self.intrusion_distance,
            "sensor_uncertainty": self.sensor_uncertainty,
            "robot_uncertainty": self.robot_uncertainty,
        }


def paper_rule(stopping_time: float) -> RuleParams:
    """lucci2020 with every budget term at its default (the paper's criterion)."""
    return RuleParams(stopping_time=stopping_time)


def parse_rule(
    table: Mapping[str, Any], stopping_time: float, *, file: str | None = None, prefix: str = "safety."
) -> RuleParams:
    """Validate the rule keys of a [safety] table (RULE_KEYS) into RuleParams; ConfigError."""

    def fail(key: str, cause: str) -> ConfigError:
        return ConfigError(cause, file=file, where=f"{prefix}{key}")

    def number(key: str, default: float | None) -> float | None:
        if key not in table:
            return default
        value = table[key]
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise fail(key, f"expected a finite number, got {value!r}")
        if value < 0:
            raise fail(key, f"must be >= 0, got {value}")
        return float(value)

    rule = table.get("rule", "lucci2020")
    if rule not in RULES:
        raise fail("rule", f"unknown rule {rule!r} (known: {', '.join(RULES)})")
    iso = RULES[rule].iso
    if not iso:
        for key in ("reaction_time", "stopping"):
            if key in table:
                raise fail(key, f"not allowed with rule {rule!r}: T_s includes every latency there")
    reaction = number("reaction_time", None)
    if iso and reaction is None:
        raise fail("reaction_time", f"missing: rule {rule!r} requires T_r [s] (no default)")
    stopping = table.get("stopping", "constant-speed")
    if stopping not in STOPPING_MODELS:
        raise fail("stopping", f"must be one of {', '.join(STOPPING_MODELS)}, got {stopping!r}")
    near, far, iso13855, assumptions = _human_speed(table, iso, fail)
    return RuleParams(
        rule=rule,
        stopping_time=float(stopping_time),
        reaction_time=reaction or 0.0,
        stopping=stopping,
        human_speed_near=near,
        human_speed_far=far,
        human_speed_iso13855=iso13855,
        intrusion_distance=number("intrusion_distance", 0.0) or 0.0,
        sensor_uncertainty=number("sensor_uncertainty", 0.0) or 0.0,
        robot_uncertainty=number("robot_uncertainty", 0.0) or 0.0,
        assumptions=assumptions,
    )


def _human_speed(
    table: Mapping[str, Any], iso: bool, fail: Any
) -> tuple[float, float, bool, tuple[str, ...]]:
    """(v_near, v_far, iso13855, assumptions) from human_speed; defaults per rule."""
    value = table.get("human_speed", "iso13855" if iso else None)
    if value is None:
        return 0.0, 0.0, False, ("human_speed = 0 m/s: the human is static during T_s (lucci2020 default)",)
    if value == "iso13855":
        return ISO13855_NEAR, ISO13855_FAR, True, ()
    if (
        isinstance(value, bool)
        or not isinstance(value, (int, float))
        or not math.isfinite(value)
        or value < 0
    ):
        raise fail("human_speed", f'expected a number >= 0 [m/s] or "iso13855", got {value!r}')
    notes: tuple[str, ...] = ()
    if iso and value < ISO13855_FAR:
        notes = (f"human_speed = {value:g} m/s is below ISO 13855's 1.6 m/s (not conservative)",)
    return float(value), float(value), False, notes

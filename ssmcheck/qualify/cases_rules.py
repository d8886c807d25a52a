"""Validation cases of the rules, the distance budget and the every-instant timeline (0.2.0).

Rules, on the one-joint arm of cases_exact (50 Hz states, commands and clouds, so every cycle's
held cloud has age 0): the human point h ahead of the tip on its tangent. With T = T_r + T_s
(constant-speed stopping) and a fixed human speed v_h, along the segment the approach speed
s L omega h / d_s grows and d_eff(s) = d_s - radius - v_h T shrinks with s, so the tip binds:

    iso15066-ssm:       utilisation = L omega T / (h - radius - v_h T)      (inf when <= 0)
    iso15066-combined:  utilisation = L omega / ((h - v_h T)/T + C sqrt(L^2/B))

Timeline, on the arm of cases_inputs (10 Hz clouds, 50 Hz commands and states): a command
spiked between two clouds must be a violation at the command's own instant.
"""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np

from .cases_exact import L1, M1, T_S, OneJoint, write_one_joint
from .cases_inputs import OMEGA, base_plan, write_cell
from .robots import PlanarArm, cell_toml, region_constant
from .rosgen import stamp_ns, write_log
from .suite import Case, CaseContext, close, expect_exit, expect_one_error_line

T_R = 0.1  # [s] reaction time
V_H = 0.5  # [m/s] human speed (a number: one speed at every distance)
RULE_SAFETY = f"reaction_time = {T_R!r}\nhuman_speed = {V_H!r}\n"


def _rule_case(
    ctx: CaseContext,
    rule: str,
    h: float,
    *,
    radius: float = 0.0,
    omega: float = 1.0,
    safety: str = RULE_SAFETY,
    code: int = 1,
) -> tuple[list[str], list[dict[str, str]]]:
    """The one-joint log under `rule` (capsule radius on the segment): exit `code`, the verdict
    names the rule's version, every one of the 26 cycles (0 .. 0.5 s at 50 Hz) is evaluated;
    returns the failures and the cycles."""
    files = write_one_joint(ctx, OneJoint(omega=omega, h=h))
    text = files.config.read_text().replace("[safety]\n", f'[safety]\nrule = "{rule}"\n{safety}')
    if radius:
        text = text.replace('["link1", "tip"]', f'["link1", "tip", {radius!r}]')
    run = ctx.verify([files.log], ctx.write("cell.toml", text))
    fails = expect_exit(run, code)
    if f"{rule}@1" not in json.dumps(run.verdict):
        fails.append(f"the verdict does not name the rule {rule}@1")
    rows = [r for r in run.rows if r["status"] in ("ok", "violation")]
    if len(rows) != 26:
        fails.append(f"{len(rows)} evaluated cycles, expected 26")
    return fails, rows


def check_iso_ssm(ctx: CaseContext) -> list[str]:
    """h = 0.3 m, T_r = 0.1 s, v_h = 0.5 m/s: S_p by hand, d_eff = 0.3 - 0.175 = 0.125 m,
    allowed = d_eff / T = 0.357 m/s < L omega = 0.5 m/s: a violation (lucci2020 gives 0.25).
    With linear stopping (k = 1/2) allowed = 0.125 / 0.225 = 0.556 m/s: utilisation 0.9, exit 0.
    With human_speed "iso13855" and h = 0.6 m (every d > 0.5 m: v_h = 1.6 m/s) d_eff = 0.04 m."""
    t = T_R + T_S
    fails, rows = _rule_case(ctx, "iso15066-ssm", 0.3)
    for r in rows:
        fails += close("d_eff", float(r["d_eff"]), 0.3 - V_H * t, rel=1e-9)
        fails += close("binding_distance", float(r["binding_distance"]), 0.3, rel=1e-9)
        fails += close("S_h", float(r["S_h"]), V_H * t, rel=1e-9)
        fails += close("utilisation", float(r["utilisation"]), L1 * t / (0.3 - V_H * t), rel=1e-9)
    for tag, safety, h, want, code in (
        ("linear", RULE_SAFETY + 'stopping = "linear"\n', 0.3, L1 * (T_R + T_S / 2) / (0.3 - V_H * t), 0),
        ("iso13855", f"reaction_time = {T_R!r}\n", 0.6, L1 * t / (0.6 - 1.6 * t), 1),
    ):
        sub = CaseContext(ctx.path(tag), ctx.runner)
        sub.workdir.mkdir()
        more, rows = _rule_case(sub, "iso15066-ssm", h, safety=safety, code=code)
        fails += [f"{tag}: {f}" for f in more]
        for r in rows[:5]:
            fails += close(f"{tag} utilisation", float(r["utilisation"]), want, rel=1e-9)
    return fails


def check_iso_combined(ctx: CaseContext) -> list[str]:
    """h = 0.2 m, omega = 2 rad/s: allowed = (0.2 - 0.175)/0.35 + C sqrt(1/M1) by hand."""
    t = T_R + T_S
    c, _ = region_constant("upper_arm")
    want = 2.0 * L1 / ((0.2 - V_H * t) / t + c * math.sqrt(1.0 / M1))
    fails, rows = _rule_case(ctx, "iso15066-combined", 0.2, omega=2.0)
    if want <= 1.0:
        return fails + [f"the case is mis-built: hand utilisation {want} is not a violation"]
    for r in rows:
        fails += close("utilisation", float(r["utilisation"]), want, rel=1e-9)
    return fails


def check_capsule_radius(ctx: CaseContext) -> list[str]:
    """A 0.06 m capsule under iso15066-ssm: d_eff = 0.3 - 0.06 - 0.175 m; h = 0.2 m with the same
    capsule leaves d_eff < 0, where any approach is an infinite utilisation."""
    t = T_R + T_S
    fails, rows = _rule_case(ctx, "iso15066-ssm", 0.3, radius=0.06)
    for r in rows:
        fails += close("radius", float(r["radius"]), 0.06, rel=1e-9)
        fails += close("utilisation", float(r["utilisation"]), L1 * t / (0.3 - 0.06 - V_H * t), rel=1e-9)
    sub = CaseContext(ctx.path("inside"), ctx.runner)
    sub.workdir.mkdir()
    more, inside = _rule_case(sub, "iso15066-ssm", 0.2, radius=0.06)
    if not rows or not inside or any(r["utilisation"] != "inf" for r in inside):
        fails.append("a cycle with d_eff <= 0 and an approaching point is not an infinite utilisation")
    return fails + more


def check_rule_keys(ctx: CaseContext) -> list[str]:
    """iso15066-ssm without reaction_time and lucci2020 with one: configuration errors naming it."""
    log = write_log(ctx.path("run.mcap"), base_plan())
    fails = []
    for name, safety in (("a", 'rule = "iso15066-ssm"'), ("b", "reaction_time = 0.1")):
        cell = write_cell(ctx, extra_safety=safety, name=f"cell_{name}.toml")
        run = ctx.verify([log], cell, tag=name)
        fails += expect_one_error_line(run.outcome, [cell.name, "reaction_time"])
    return fails


SPIKE_T = 0.54  # [s] between the clouds of 0.5 s and 0.6 s


def _spiked(t: float) -> np.ndarray:
    return np.array([6.0 if abs(t - SPIKE_T) < 1e-9 else OMEGA])


def check_spike_between_clouds(ctx: CaseContext) -> list[str]:
    """One command of 6 rad/s at 0.54 s, between two clouds: at 6 rad/s the tip's speed is 3 m/s,
    far above the ~1.6 m/s that the human point 0.3 m ahead allows (utilisation 0.25 at 1 rad/s
    times 6, minus the 0.04 rad the arm turned since the cloud): exit 1, violating only there, as
    a command-event cycle holding the 0.5 s cloud (cloud_age 0.04 s)."""
    log = write_log(ctx.path("run.mcap"), base_plan(command_qd=_spiked))
    run = ctx.verify([log], write_cell(ctx))
    fails = expect_exit(run, 1)
    bad = [r for r in run.rows if r["status"] == "violation"]
    if [r["stamp_ns"] for r in bad] != [str(stamp_ns(SPIKE_T))]:
        fails.append(f"violations at {[r['stamp_ns'] for r in bad]}, expected only {stamp_ns(SPIKE_T)}")
        return fails
    if "command" not in bad[0]["event"] or bad[0]["cloud_stamp_ns"] != str(stamp_ns(0.5)):
        fails.append(f"the spike's cycle is {bad[0]['event']} holding {bad[0]['cloud_stamp_ns']}")
    fails += close("cloud_age", float(bad[0]["cloud_age"]), SPIKE_T - 0.5, rel=1e-6)
    n_instants = len({r["stamp_ns"] for r in run.rows})
    if n_instants != 51:  # 0 .. 1 s at 50 Hz, from the first cloud (at 0 s) on
        fails.append(f"{n_instants} audited instants, expected the 51 control instants")
    return fails


def check_coverage(ctx: CaseContext) -> list[str]:
    """States from 0 s, first cloud at 0.7 s, last message at 1.5 s: before_first_cloud_s = 0.7,
    audited_s = 0.8, and verified + unverifiable = audited."""
    log = write_log(ctx.path("run.mcap"), base_plan(duration=1.5, skip_cloud=lambda t: t < 0.65))
    run = ctx.verify([log], write_cell(ctx))
    fails = expect_exit(run, 3)
    if run.verdict is None:
        return fails + ["no verdict"]
    cov = run.verdict["recordings"][0].get("coverage") or run.verdict.get("coverage")
    if not isinstance(cov, dict):
        return fails + ["the verdict has no coverage"]
    fails += close("before_first_cloud_s", float(cov["before_first_cloud_s"]), 0.7, rel=1e-6)
    fails += close("audited_s", float(cov["audited_s"]), 0.8, rel=1e-6)
    total = float(cov["verified_s"]) + float(cov["unverifiable_s"])
    return fails + close("verified_s + unverifiable_s", total, float(cov["audited_s"]), rel=1e-9)


def check_partial_states(ctx: CaseContext) -> list[str]:
    """A two-joint arm whose joint states come as one message per joint on one topic gives the
    cycles table of the same log with one message per instant (each joint from its own messages)."""
    arm = PlanarArm((0.4, 0.3), (3.0, 1.5))
    ctx.write("arm.urdf", arm.urdf())
    cell = ctx.write("cell.toml", cell_toml(urdf="arm.urdf", segments=arm.segments, labels={3: "upper_arm"}))
    plan = base_plan(
        joints=["j1", "j2"],
        q=lambda t: np.array([-1.0 + 0.5 * t, 0.3 + 0.4 * t]),
        qd=lambda t: np.array([0.5, 0.4]),
        cloud=lambda t: (np.array([[0.2, 0.6, 0.0]]), np.array([3])),
    )
    whole = ctx.verify([write_log(ctx.path("whole.mcap"), plan)], cell, tag="whole")
    split = ctx.verify(
        [write_log(ctx.path("split.mcap"), dataclasses.replace(plan, split_states=True))], cell
    )
    fails = expect_exit(whole, 0) + expect_exit(split, 0)
    strip = [{k: v for k, v in r.items() if k != "log"} for r in whole.rows]
    if not strip or strip != [{k: v for k, v in r.items() if k != "log"} for r in split.rows]:
        fails.append("the per-joint messages gave another cycles table")
    return fails


CASES = [
    Case(
        "iso15066_ssm_hand_sp",
        ("SSM-REQ-016", "SSM-REQ-018", "SSM-REQ-020", "SSM-REQ-121"),
        "S_p by hand on the one-joint arm: d_eff = d - v_h (T_r + T_s), allowed = d_eff/(T_r + T_s)",
        check_iso_ssm,
    ),
    Case(
        "iso15066_combined_hand",
        ("SSM-REQ-017", "SSM-REQ-018"),
        "iso15066-combined: allowed = d_eff/(T_r + T_s) + C sqrt(1/m) by hand",
        check_iso_combined,
    ),
    Case(
        "capsule_radius",
        ("SSM-REQ-021", "SSM-REQ-016"),
        "a 0.06 m capsule shortens d_eff by hand; d_eff <= 0 is an infinite utilisation",
        check_capsule_radius,
    ),
    Case(
        "rule_keys",
        ("SSM-REQ-019", "SSM-REQ-122"),
        "iso15066-ssm without reaction_time, lucci2020 with one: configuration errors",
        check_rule_keys,
    ),
    Case(
        "command_spike_between_clouds",
        ("SSM-REQ-037",),
        "a 6 rad/s command between two clouds is a violation at its own instant",
        check_spike_between_clouds,
    ),
    Case(
        "coverage_hand",
        ("SSM-REQ-038", "SSM-REQ-123"),
        "coverage of a log whose first cloud comes at 0.7 s: 0.7 s before, 0.8 s audited",
        check_coverage,
    ),
    Case(
        "partial_joint_states",
        ("SSM-REQ-039",),
        "one JointState per joint on one topic: the cycles of the whole-message log",
        check_partial_states,
    ),
]

"""Validation cases: readers that must give the hand numbers, damage, and the tool's outputs.

The numbers of the one-joint base log (cases_inputs.base_plan) by hand: the tip binds (see
cases_exact), utilisation = L omega / (h/T_s + C L/sqrt(m L^2)) at every cloud cycle.
"""

from __future__ import annotations

import math
import shutil
from pathlib import Path

import numpy as np

from . import damage
from .cases_inputs import OMEGA, H, base_plan, human_point, violating_plan, write_cell
from .robots import region_constant
from .rosgen import LogPlan, StaticTransform, stamp_ns, write_log
from .suite import Case, CaseContext, Verified, close, expect_exit, expect_one_error_line

T_S = 0.25
#: rotation by 90 degrees about z (x, y, z, w) and a translation [m]: the camera's pose in base
ROT_Z90 = (0.0, 0.0, math.sqrt(0.5), math.sqrt(0.5))
CAMERA_AT = (1.0, 0.0, 1.0)


def hand_utilisation(omega: float = OMEGA, h: float = H) -> float:
    c, _ = region_constant("upper_arm")
    return 0.5 * omega / (h / T_S + c * math.sqrt(0.25 / (2.0 * 0.25)))


def check_hand_numbers(run: Verified, plan: LogPlan, rel: float = 1e-9) -> list[str]:
    """Exit 0 and the hand utilisation at every cloud stamp."""
    fails = expect_exit(run, 0)
    stamps = {str(stamp_ns(t)) for t in plan.cloud_times()}
    rows = [r for r in run.rows if r["stamp_ns"] in stamps]
    if len(rows) != len(stamps):
        return fails + [f"{len(rows)} cycles at the {len(stamps)} cloud stamps"]
    for row in rows:
        fails += close(f"utilisation at {row['t']} s", float(row["utilisation"]), hand_utilisation(), rel=rel)
    return fails


def in_camera(p: np.ndarray) -> np.ndarray:
    """A base-frame point [m] in the camera frame (camera pose ROT_Z90 at CAMERA_AT): R^T (p - t)."""
    d = p - np.array(CAMERA_AT)
    return np.array([d[1], -d[0], d[2]])


def _camera_plan(tf: bool) -> LogPlan:
    return base_plan(
        frame="camera",
        cloud=lambda t: (in_camera(human_point(t))[None, :], np.array([3])),
        static_tf=StaticTransform("base", "camera", CAMERA_AT, ROT_Z90) if tf else None,
    )


def check_tf_static(ctx: CaseContext) -> list[str]:
    plan = _camera_plan(tf=True)
    return check_hand_numbers(ctx.verify([write_log(ctx.path("run.mcap"), plan)], write_cell(ctx)), plan)


def check_config_transform(ctx: CaseContext) -> list[str]:
    plan = _camera_plan(tf=False)
    extra = (
        '\n[cloud]\ntransform = { parent = "base", child = "camera", translation = [1.0, 0.0, 1.0], '
        f"rotation_xyzw = [0.0, 0.0, {ROT_Z90[2]!r}, {ROT_Z90[3]!r}] }}\n"
    )
    return check_hand_numbers(
        ctx.verify([write_log(ctx.path("run.mcap"), plan)], write_cell(ctx, extra=extra)), plan
    )


def check_float32(ctx: CaseContext) -> list[str]:
    plan = base_plan(float64_cloud=False)
    return check_hand_numbers(
        ctx.verify([write_log(ctx.path("run.mcap"), plan)], write_cell(ctx)), plan, rel=1e-5
    )


def check_nan_points(ctx: CaseContext) -> list[str]:
    nan = np.full((2, 3), math.nan)
    plan = base_plan(cloud=lambda t: (np.vstack([human_point(t)[None, :], nan]), np.array([3, 3, 3])))
    run = ctx.verify([write_log(ctx.path("run.mcap"), plan)], write_cell(ctx))
    fails = check_hand_numbers(run, plan)
    stamps = {str(stamp_ns(t)) for t in plan.cloud_times()}
    wrong = [r for r in run.rows if r["stamp_ns"] in stamps and r["n_dropped"] != "2"]
    return fails + [f"n_dropped {r['n_dropped']} at {r['t']} s, expected 2" for r in wrong[:3]]


def check_empty_cloud(ctx: CaseContext) -> list[str]:
    plan = base_plan(cloud=lambda t: (np.zeros((0, 3)), np.zeros(0, int)))
    run = ctx.verify([write_log(ctx.path("run.mcap"), plan)], write_cell(ctx))
    fails = expect_exit(run, 0)
    counts = run.verdict["recordings"][0]["counts"] if run.verdict else {}
    if not counts.get("cycles") or counts.get("no_human") != counts.get("cycles"):
        fails.append(f"counts {counts}: every cycle should be ok with no human")
    return fails + [f"status {r['status']} at {r['t']} s" for r in run.rows if r["status"] != "ok"][:3]


def check_ignored_label(ctx: CaseContext) -> list[str]:
    """A point with label 9 touching the tip would violate; [labels] ignore = [9] drops it."""

    def cloud(t: float) -> tuple[np.ndarray, np.ndarray]:
        a = -1.0 + OMEGA * t
        touching = 0.5 * np.array([math.cos(a), math.sin(a), 0.0]) + 0.001 * np.array(
            [-math.sin(a), math.cos(a), 0.0]
        )
        return np.vstack([human_point(t), touching]), np.array([3, 9])

    plan = base_plan(cloud=cloud)
    run = ctx.verify([write_log(ctx.path("run.mcap"), plan)], write_cell(ctx, extra="ignore = [9]"))
    return check_hand_numbers(run, plan)


def check_joint_map(ctx: CaseContext) -> list[str]:
    plan = base_plan(joints=["arm_joint_1"])
    cell = write_cell(ctx, tool_frame='tool_frame = "tip"\njoint_map = { arm_joint_1 = "j1" }')
    return check_hand_numbers(ctx.verify([write_log(ctx.path("run.mcap"), plan)], cell), plan)


def check_no_command(ctx: CaseContext) -> list[str]:
    plan = base_plan(command=False)
    run = ctx.verify([write_log(ctx.path("run.mcap"), plan)], write_cell(ctx, command=False))
    fails = check_hand_numbers(run, plan)
    said = " ".join(run.verdict["recordings"][0]["assumptions"]) if run.verdict else ""
    if "no command topic" not in said or "measured" not in said:
        fails.append(f"the verdict does not say the measured velocity was checked: {said!r}")
    return fails


def check_bag_directory(ctx: CaseContext) -> list[str]:
    """The base log split at 0.5 s into two files of one bag: the single file's cycles."""
    bag = ctx.path("bag")
    bag.mkdir()
    for i, (lo, hi) in enumerate(((-1.0, 0.5), (0.5, 2.0))):

        def inside(t: float, lo: float = lo, hi: float = hi) -> bool:
            return not lo < t <= hi

        write_log(bag / f"bag_{i}.mcap", base_plan(skip_state=inside, skip_command=inside, skip_cloud=inside))
    cell = write_cell(ctx)
    whole = ctx.verify([write_log(ctx.path("run.mcap"), base_plan())], cell, tag="_whole")
    split = ctx.verify([bag], cell, tag="_split")
    fails = check_hand_numbers(split, base_plan())
    key = ("stamp_ns", "status", "utilisation", "delta")
    if [tuple(r[k] for k in key) for r in split.rows] != [tuple(r[k] for k in key) for r in whole.rows]:
        fails.append("the split bag's cycles differ from the single file's")
    return fails


# --------------------------------------------------------------------------- damage


def _damaged(ctx: CaseContext, plan: LogPlan, edit: str) -> tuple[Path, Path]:
    intact = write_log(ctx.path("intact.mcap"), plan)
    if edit == "truncate":
        return damage.truncate(intact, ctx.path("run.mcap"), 0.6), intact
    return damage.flip_in_chunk(intact, ctx.path("run.mcap"), 2), intact


def check_damage(ctx: CaseContext, edit: str, fragment: str, violating: bool = False) -> list[str]:
    plan = violating_plan(3.0) if violating else base_plan(duration=3.0)
    log, _ = _damaged(ctx, plan, edit)
    run = ctx.verify([log], write_cell(ctx))
    fails = expect_one_error_line(run.outcome, ["run.mcap", fragment])
    if run.verdict is None:
        return fails + ["no verdict written for a damaged log"]
    rec = run.verdict["recordings"][0]
    if not rec["damage"]:
        fails.append("the verdict does not describe the damage")
    if rec["counts"]["cycles"] == 0:
        fails.append("the readable part was not verified (0 cycles)")
    if violating and rec["counts"]["violations"] == 0:
        fails.append("the violations in the readable part are not reported")
    return fails


def check_mutations(ctx: CaseContext) -> list[str]:
    """10 seeded byte mutations: each exits 2 or gives the intact log's cycles table exactly."""
    plan = base_plan()
    intact = write_log(ctx.path("run.mcap"), plan)
    cell = write_cell(ctx)
    ref = ctx.verify([intact], cell, tag="_intact")
    fails = expect_exit(ref, 0)
    reference = ctx.path("cycles_intact.csv").read_bytes()
    for i, mutated in enumerate(damage.mutations(intact, ctx.workdir, 10, seed=20)):
        folder = ctx.path(f"m{i:02d}")
        folder.mkdir()
        log = folder / "run.mcap"
        shutil.move(mutated, log)
        run = ctx.verify([log], cell, tag=f"_m{i:02d}")
        if run.outcome.exit_code == 2:
            continue
        got = (
            ctx.path(f"cycles_m{i:02d}.csv").read_bytes()
            if ctx.path(f"cycles_m{i:02d}.csv").exists()
            else b""
        )
        if got != reference or run.outcome.exit_code != 0:
            fails.append(
                f"mutation {i}: exit {run.outcome.exit_code} and a cycles table that differs from the intact log's"
            )
    return fails


INPUT_CASES = [
    Case(
        "tf_static_camera_frame",
        ("SSM-REQ-050", "SSM-REQ-058"),
        "clouds in a rotated camera frame, /tf_static: the base-frame numbers",
        check_tf_static,
    ),
    Case(
        "config_camera_transform",
        ("SSM-REQ-058",),
        "clouds in a rotated camera frame, [cloud] transform: the base-frame numbers",
        check_config_transform,
    ),
    Case("float32_cloud", ("SSM-REQ-059",), "float32 coordinates: the hand numbers to 1e-5", check_float32),
    Case(
        "nan_points_dropped",
        ("SSM-REQ-055",),
        "two NaN points per cloud dropped and counted; the rest verified",
        check_nan_points,
    ),
    Case(
        "empty_cloud",
        ("SSM-REQ-056",),
        "clouds with zero points: every cycle ok, counted as no human",
        check_empty_cloud,
    ),
    Case(
        "ignored_label",
        ("SSM-REQ-057",),
        "a violating point with an ignored label is dropped",
        check_ignored_label,
    ),
    Case("joint_map", ("SSM-REQ-060",), "log joint arm_joint_1 mapped to the model's j1", check_joint_map),
    Case(
        "no_command_topic",
        ("SSM-REQ-014",),
        "without a command topic the measured velocity is checked, and said",
        check_no_command,
    ),
    Case(
        "bag_directory",
        ("SSM-REQ-051",),
        "a bag split in two files reads as the single file",
        check_bag_directory,
    ),
    Case(
        "truncated_log",
        ("SSM-REQ-052", "SSM-REQ-124"),
        "a log cut at 60 %: exit 2, the part before verified",
        lambda ctx: check_damage(ctx, "truncate", "damaged"),
    ),
    Case(
        "chunk_crc_failure",
        ("SSM-REQ-053",),
        "one bit flipped in an uncompressed chunk: CRC failure, exit 2",
        lambda ctx: check_damage(ctx, "flip", "CRC"),
    ),
    Case(
        "violation_in_damaged_log",
        ("SSM-REQ-124",),
        "a violating log cut at 60 %: exit 2, violations still counted",
        lambda ctx: check_damage(ctx, "truncate", "damaged", violating=True),
    ),
    Case(
        "mutated_logs",
        ("SSM-REQ-061",),
        "10 seeded byte mutations: exit 2 or the intact cycles table, byte for byte",
        check_mutations,
    ),
]

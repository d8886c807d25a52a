"""Validation cases on generated timelines and damaged or hostile inputs, with known outcomes.

Every log is the one-joint arm of cases_exact (1 rad/s, a human point 0.3 m ahead of the tip,
utilisation about 0.25) with one thing changed; the expected exit status and message fragment
follow from the contract, not from running the tool.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .robots import PlanarArm, cell_toml
from .rosgen import LogPlan, write_log
from .suite import Case, CaseContext, Verified, expect_exit, expect_one_error_line

ARM = PlanarArm((0.5,), (2.0,))
OMEGA, H = 1.0, 0.3  # [rad/s], [m]


def _q(t: float) -> np.ndarray:
    return np.array([-1.0 + OMEGA * t])


def human_point(t: float) -> np.ndarray:
    """The human point [m] 0.3 m ahead of the tip on its tangent, at t [s]."""
    a = _q(t)[0]
    return np.array([0.5 * math.cos(a) - H * math.sin(a), 0.5 * math.sin(a) + H * math.cos(a), 0.0])


def violating_plan(duration: float = 1.0) -> LogPlan:
    """1.5 rad/s from -2.2 rad, a point 2 cm ahead of the tip (closer than d_min): pure PFL binds,
    utilisation = omega sqrt(m L^2)/(C L) = 1.22 by hand; joint within its limits for 3 s."""

    def q(t: float) -> np.ndarray:
        return np.array([-2.2 + 1.5 * t])

    def cloud(t: float) -> tuple[np.ndarray, np.ndarray]:
        a = q(t)[0]
        tip = 0.5 * np.array([math.cos(a), math.sin(a), 0.0])
        return (tip + 0.02 * np.array([-math.sin(a), math.cos(a), 0.0]))[None, :], np.array([3])

    return base_plan(q=q, qd=lambda t: np.array([1.5]), cloud=cloud, duration=duration)


def base_plan(**changes: object) -> LogPlan:
    """1 s, 50 Hz states and commands, 10 Hz clouds of one upper_arm point; `changes` replace fields."""
    plan = LogPlan(
        joints=["j1"],
        q=_q,
        qd=lambda t: np.array([OMEGA]),
        cloud=lambda t: (human_point(t)[None, :], np.array([3])),
        duration=1.0,
        state_rate=50,
        cloud_rate=10,
    )
    return dataclasses.replace(plan, **changes)  # type: ignore[arg-type]


def write_cell(
    ctx: CaseContext,
    *,
    command: bool = True,
    extra: str = "",
    extra_safety: str = "",
    name: str = "cell.toml",
    **kw: object,
) -> Path:
    """The arm's URDF and a cell configuration for it."""
    ctx.write("arm.urdf", ARM.urdf())
    text = cell_toml(
        urdf="arm.urdf",
        segments=ARM.segments,
        labels={3: "upper_arm"},
        command=command,
        extra=extra,
        extra_safety=extra_safety,
    )
    for old, new in kw.items():  # whole-line replacements: key -> new line
        text = "\n".join(str(new) if ln.startswith(f"{old} =") else ln for ln in text.splitlines()) + "\n"
    return ctx.write(name, text)


def reasons(run: Verified) -> str:
    """Every unverifiable reason of the verdict, joined."""
    if run.verdict is None:
        return ""
    return " | ".join(u["reason"] for r in run.verdict["recordings"] for u in r["unverifiable"])


def unverifiable_case(
    name: str, reqs: tuple[str, ...], summary: str, plan: LogPlan, fragment: str, *, command: bool = True
) -> Case:
    """The log must exit 3 with `fragment` among the verdict's unverifiable reasons."""

    def check(ctx: CaseContext) -> list[str]:
        log = write_log(ctx.path("run.mcap"), plan)
        run = ctx.verify([log], write_cell(ctx, command=command))
        fails = expect_exit(run, 3)
        if fragment not in reasons(run):
            fails.append(f"{fragment!r} not among the unverifiable reasons {reasons(run)!r}")
        return fails

    return Case(name, (*reqs, "SSM-REQ-123"), summary, check)


def error_case(
    name: str,
    reqs: tuple[str, ...],
    summary: str,
    make: Callable[[CaseContext], tuple[Sequence[Path], Path]],
    fragments: Sequence[str],
) -> Case:
    """`make` writes (logs, config); the run must exit 2 with one error line holding the fragments."""

    def check(ctx: CaseContext) -> list[str]:
        logs, config = make(ctx)
        run = ctx.verify(logs, config)
        return expect_one_error_line(run.outcome, fragments)

    return Case(name, (*reqs, "SSM-REQ-122"), summary, check)


def _log_with(plan: LogPlan, **cell: Any) -> Callable[[CaseContext], tuple[Sequence[Path], Path]]:
    return lambda ctx: ([write_log(ctx.path("run.mcap"), plan)], write_cell(ctx, **cell))


def _nan_cloud(t: float) -> tuple[np.ndarray, np.ndarray]:
    pts = np.full((3, 3), math.nan) if abs(t - 0.5) < 1e-9 else human_point(t)[None, :]
    return pts, np.full(len(pts), 3)


def _nan_state(t: float) -> np.ndarray:
    return np.array([math.nan]) if abs(t - 0.5) < 1e-9 else _q(t)


TIMELINE = [
    unverifiable_case(
        "stale_state",
        ("SSM-REQ-031",),
        "no joint state for 0.14 s around a cloud (max_state_age 0.02 s)",
        base_plan(skip_state=lambda t: 0.43 < t < 0.57),
        "stale joint state",
    ),
    unverifiable_case(
        "command_too_old",
        ("SSM-REQ-032",),
        "the command stream stops at 0.4 s (max_command_age 0.1 s)",
        base_plan(skip_command=lambda t: t > 0.4),
        "too old",
    ),
    unverifiable_case(
        "camera_dropout",
        ("SSM-REQ-033",),
        "no cloud between 0.4 s and 1.6 s (max_cloud_period 0.5 s)",
        base_plan(duration=2.0, skip_cloud=lambda t: 0.35 < t < 1.65),
        "camera dropout",
    ),
    unverifiable_case(
        "no_cloud_at_start",
        ("SSM-REQ-033",),
        "the first cloud comes 0.7 s after the first message",
        base_plan(duration=1.5, skip_cloud=lambda t: t < 0.65),
        "at the start of the recording",
    ),
    unverifiable_case(
        "nan_joint_position",
        ("SSM-REQ-034",),
        "a NaN joint position at a cloud's stamp",
        base_plan(q=_nan_state),
        "non-finite joint position",
    ),
    unverifiable_case(
        "cloud_stamp_repeated",
        ("SSM-REQ-035",),
        "two different clouds on one stamp",
        base_plan(extra_clouds=[(0.5, human_point(0.2)[None, :], np.array([3]))]),
        "cloud stamp not after",
    ),
    unverifiable_case(
        "nothing_to_check",
        ("SSM-REQ-036",),
        "no command topic and joint states without velocities",
        base_plan(command=False, state_velocity=False),
        "no measured joint velocity",
        command=False,
    ),
    unverifiable_case(
        "all_points_nan",
        ("SSM-REQ-055",),
        "a cloud whose 3 points are all NaN",
        base_plan(cloud=_nan_cloud),
        "non-finite",
    ),
    unverifiable_case(
        "no_cycle_at_all",
        (),
        "a cloud topic without a single message",
        base_plan(skip_cloud=lambda t: True, cloud_channel=True),
        "no cloud",
    ),
]

READERS = [
    error_case(
        "unmapped_label",
        ("SSM-REQ-057",),
        "a point with label 7, which [labels] does not map",
        _log_with(base_plan(cloud=lambda t: (human_point(t)[None, :], np.array([7])))),
        ["run.mcap", "/human/points", "unmapped label 7"],
    ),
    error_case(
        "missing_topic",
        ("SSM-REQ-054",),
        "the configured cloud topic /people is not in the log",
        lambda ctx: (
            [write_log(ctx.path("run.mcap"), base_plan())],
            write_cell(ctx, human_cloud='human_cloud = "/people"'),
        ),
        ["run.mcap", "/people", "not found"],
    ),
    error_case(
        "not_an_mcap_file",
        ("SSM-REQ-054",),
        "a text file given as the log",
        lambda ctx: ([ctx.write("run.mcap", "not a log\n")], write_cell(ctx)),
        ["run.mcap", "not an MCAP file"],
    ),
    error_case(
        "unknown_cloud_frame",
        ("SSM-REQ-058",),
        "clouds in frame camera_9 with no transform to the base",
        _log_with(base_plan(frame="camera_9")),
        ["run.mcap", "/human/points", "camera_9"],
    ),
    error_case(
        "duplicate_joint_name",
        ("SSM-REQ-060",),
        "one joint named twice in one JointState",
        _log_with(
            base_plan(
                joints=["j1", "j1"], q=lambda t: np.repeat(_q(t), 2), qd=lambda t: np.array([OMEGA, OMEGA])
            )
        ),
        ["run.mcap", "duplicate joint names", "j1"],
    ),
    error_case(
        "missing_model_joint",
        ("SSM-REQ-060",),
        "the log names j9 instead of the model's j1",
        _log_with(base_plan(joints=["j9"])),
        ["run.mcap", "no value for model joint(s) j1"],
    ),
    error_case(
        "force_scale_too_big",
        ("SSM-REQ-012",),
        "force_scale = 1.5 (must lie in (0, 1])",
        lambda ctx: (
            [write_log(ctx.path("run.mcap"), base_plan())],
            write_cell(ctx, extra_safety="force_scale = 1.5"),
        ),
        ["cell.toml", "force_scale"],
    ),
    error_case(
        "stopping_time_zero",
        ("SSM-REQ-012",),
        "stopping_time = 0 (must be > 0)",
        lambda ctx: (
            [write_log(ctx.path("run.mcap"), base_plan())],
            write_cell(ctx, stopping_time="stopping_time = 0.0"),
        ),
        ["cell.toml", "stopping_time"],
    ),
    error_case(
        "negative_d_min",
        ("SSM-REQ-012",),
        "d_min = -0.01 (must be >= 0)",
        lambda ctx: ([write_log(ctx.path("run.mcap"), base_plan())], write_cell(ctx, d_min="d_min = -0.01")),
        ["cell.toml", "d_min"],
    ),
    error_case(
        "misspelt_key",
        ("SSM-REQ-024",),
        "stoping_time (misspelt) in [safety]: rejected, not ignored",
        lambda ctx: (
            [write_log(ctx.path("run.mcap"), base_plan())],
            write_cell(ctx, extra_safety="stoping_time = 9.0"),
        ),
        ["cell.toml", "stoping_time", "unknown key"],
    ),
    error_case(
        "segment_not_rigid",
        ("SSM-REQ-015",),
        "a segment base->tip across the moving joint j1",
        lambda ctx: (
            [write_log(ctx.path("run.mcap"), base_plan())],
            write_cell(ctx, segments='segments = [["base", "tip"]]'),
        ),
        ["cell.toml", "robot.segments", "not fixed"],
    ),
]

"""Validation cases of the trust gate, output safety and exit 4 (0.2.0), with known outcomes.

Every log is the one-joint arm of cases_inputs with one thing made untrustworthy; the expected
exit status and the message fragment follow from the contract, the numbers of the logs that must
pass from the hand formula of cases_outputs.
"""

from __future__ import annotations

import dataclasses
import json
import os
import re
import subprocess
import sys

import numpy as np

from .cases_inputs import H, _q, base_plan, human_point, write_cell
from .cases_outputs import _camera_plan, check_hand_numbers
from .robots import PlanarArm, cell_toml
from .rosgen import StaticTransform, write_log
from .suite import Case, CaseContext, Outcome, expect_exit, expect_one_error_line


def check_massless_body(ctx: CaseContext) -> list[str]:
    """link1 without <inertial>, made invertible by armature: a configuration error naming link1;
    with assume_massless = ["link1"] it is audited and the assumption stated."""
    log = write_log(ctx.path("run.mcap"), base_plan())
    fails = []
    for name, line in (
        ("a", "armature = [0.5]"),
        ("b", 'armature = [0.5]\nassume_massless = ["link1", "tip"]'),
    ):
        cell = write_cell(ctx, tool_frame=f'tool_frame = "tip"\n{line}', name=f"cell_{name}.toml")
        ctx.write(
            "arm.urdf", re.sub(r"<inertial>.*?</inertial>", "", ctx.path("arm.urdf").read_text(), flags=re.S)
        )
        run = ctx.verify([log], cell, tag=name)
        if name == "a":
            fails += expect_one_error_line(run.outcome, [cell.name, "link1"])
        else:
            fails += expect_exit(run, 0)
            if "link1" not in json.dumps((run.verdict or {}).get("assumptions", run.verdict)):
                fails.append("assume_massless is not stated among the verdict's assumptions")
    return fails


def check_zero_velocity_driver(ctx: CaseContext) -> list[str]:
    """A driver publishing velocity 0 while the arm turns at 1 rad/s, no command topic: an input
    error naming j1; with velocity_from_positions = true the positions give 1 rad/s: hand numbers."""
    plan = base_plan(command=False, qd=lambda t: np.array([0.0]))
    log = write_log(ctx.path("run.mcap"), plan)
    run = ctx.verify([log], write_cell(ctx, command=False), tag="a")
    fails = expect_one_error_line(run.outcome, ["run.mcap", "j1"])
    cell = write_cell(ctx, command=False, extra_safety="velocity_from_positions = true", name="cell_b.toml")
    return fails + check_hand_numbers(ctx.verify([log], cell), plan, rel=1e-6)


def check_degrees_log(ctx: CaseContext) -> list[str]:
    """Positions logged in degrees (-57 deg beyond the +-3 rad limits): an input error, degrees hint."""
    plan = base_plan(q=lambda t: np.degrees(_q(t)))
    run = ctx.verify([write_log(ctx.path("run.mcap"), plan)], write_cell(ctx))
    return expect_one_error_line(run.outcome, ["run.mcap", "j1", "degree"])


def check_fixed_joint_contradicted(ctx: CaseContext) -> list[str]:
    """fixed_joints j2 = 0 while the log carries j2 = 0.5 rad: an input error naming j2."""
    arm = PlanarArm((0.4, 0.3), (3.0, 1.5))
    ctx.write("arm.urdf", arm.urdf())
    text = cell_toml(urdf="arm.urdf", segments=arm.segments, labels={3: "upper_arm"})
    cell = ctx.write("cell.toml", text.replace("[topics]", "[robot.fixed_joints]\nj2 = 0.0\n\n[topics]"))
    plan = base_plan(
        joints=["j1", "j2"], q=lambda t: np.array([-1.0 + t, 0.5]), qd=lambda t: np.array([1.0, 0.0])
    )
    run = ctx.verify([write_log(ctx.path("run.mcap"), plan)], cell)
    return expect_one_error_line(run.outcome, ["run.mcap", "j2"])


def _far_cloud(t: float) -> tuple[np.ndarray, np.ndarray]:
    far = np.array([[2000.0, 0.0, 0.0], [1e160, -1e160, 0.0]])
    return np.vstack([human_point(t)[None, :], far]), np.array([3, 3, 3])


def check_far_points(ctx: CaseContext) -> list[str]:
    """Two points beyond 1 km (2 km and 1e160 m) in every cloud: dropped and counted (n_dropped =
    2), no overflow, the hand utilisation of the one real point."""
    plan = base_plan(cloud=_far_cloud)
    run = ctx.verify([write_log(ctx.path("run.mcap"), plan)], write_cell(ctx))
    fails = check_hand_numbers(run, plan, rel=1e-9)
    clouds = [r for r in run.rows if "cloud" in r.get("event", "cloud")]
    if not clouds or any(r["n_dropped"] != "2" for r in clouds):
        fails.append(f"n_dropped {sorted({r['n_dropped'] for r in clouds})}, expected 2 in every cloud cycle")
    return fails


def check_hostile_layouts(ctx: CaseContext) -> list[str]:
    """A /tf_static pose that changes at 0.5 s, a cloud whose y field overlaps x, and a [labels]
    key "03": each an input or configuration error (exit 2) naming the cause."""
    moved = StaticTransform("base", "camera", (1.2, 0.0, 1.0), (0.0, 0.0, 0.0, 1.0))
    plan = _camera_plan(tf=True)
    tf_log = write_log(ctx.path("tf.mcap"), dataclasses.replace(plan, static_tf_change=moved))
    fails = expect_one_error_line(
        ctx.verify([tf_log], write_cell(ctx), tag="a").outcome, ["tf.mcap", "tf_static"]
    )
    overlap = write_log(ctx.path("overlap.mcap"), base_plan(overlap_fields=True))
    fails += expect_one_error_line(ctx.verify([overlap], write_cell(ctx), tag="b").outcome, ["overlap.mcap"])
    cell = write_cell(ctx, name="cell_c.toml")
    cell.write_text(cell.read_text().replace('3 = "upper_arm"', '03 = "upper_arm"'))
    run = ctx.verify([write_log(ctx.path("run.mcap"), base_plan())], cell, tag="c")
    return fails + expect_one_error_line(run.outcome, ["cell_c.toml", "03"])


def check_output_safety(ctx: CaseContext) -> list[str]:
    """--json naming the input log, and --json X --cycles X: usage errors before any work; the log
    keeps its bytes and nothing is written."""
    log = write_log(ctx.path("run.mcap"), base_plan())
    cell, before = write_cell(ctx), log.read_bytes()
    out = ctx.runner(["verify", str(log), "--config", str(cell), "--json", str(log), "--quiet"])
    fails = expect_one_error_line(out, ["run.mcap"])
    if log.read_bytes() != before:
        fails.append("the input log was changed")
    same = ctx.path("same.out")
    out = ctx.runner(["verify", str(log), "--config", str(cell), "--json", str(same), "--cycles", str(same)])
    fails += expect_one_error_line(out, ["same.out"])
    if same.exists():
        fails.append("a refused output was written")
    return fails


def check_non_regular_files(ctx: CaseContext) -> list[str]:
    """--config /dev/zero and urdf = "/dev/zero": configuration errors, at once (no endless read)."""
    if not os.path.exists("/dev/zero"):
        return []  # no such device on this OS: nothing that could read without end
    log = write_log(ctx.path("run.mcap"), base_plan())
    out = ctx.runner(["verify", str(log), "--config", "/dev/zero", "--quiet"])
    fails = expect_one_error_line(out, ["/dev/zero", "regular file"])
    cell = write_cell(ctx, urdf='urdf = "/dev/zero"')
    return fails + expect_one_error_line(ctx.verify([log], cell).outcome, ["/dev/zero"])


def check_stdout_outputs(ctx: CaseContext) -> list[str]:
    """--json - puts only the verdict on stdout; --cycles - only the CSV (51 rows + header)."""
    log, cell = write_log(ctx.path("run.mcap"), base_plan()), write_cell(ctx)
    out = ctx.runner(["verify", str(log), "--config", str(cell), "--json", "-", "--quiet"])
    fails = expect_exit(out, 0)
    try:
        if json.loads(out.stdout)["exit_status"] != 0:
            fails.append("the verdict on stdout does not say exit_status 0")
    except (ValueError, KeyError):
        fails.append(f"stdout is not only the verdict: {out.stdout[:200]!r}")
    out = ctx.runner(["verify", str(log), "--config", str(cell), "--cycles", "-", "--quiet"])
    lines = out.stdout.splitlines()
    if not lines or not lines[0].startswith("log,") or len(lines) != 52:
        fails.append(f"stdout is not only the cycles CSV ({len(lines)} lines)")
    return fails + expect_exit(out, 0)


#: fault injection: the engine as the audit calls it replaced by one that raises (a bug)
_BROKEN = (
    "import sys, ssmcheck.audit.evaluate as a\n"
    "def broken(*args, **kw):\n    raise RuntimeError('injected fault')\n"
    "a.evaluate_velocities = broken\nfrom ssmcheck.cli import main\n"
    "sys.argv = ['ssmcheck', *sys.argv[1:]]\nmain()\n"
)


def check_internal_error(ctx: CaseContext) -> list[str]:
    """A bug (injected into a separate process) is exit 4 with one line naming a crash file that
    holds the traceback; never 0 or 2."""
    log, cell = write_log(ctx.path("run.mcap"), base_plan()), write_cell(ctx)
    proc = subprocess.run(
        [sys.executable, "-c", _BROKEN, "verify", str(log), "--config", str(cell), "--quiet"],
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
        env={**os.environ, "XDG_CACHE_HOME": str(ctx.workdir)},
    )
    out = Outcome(proc.returncode, proc.stdout, proc.stderr)
    fails = expect_exit(out, 4)
    lines = out.stderr.strip().splitlines()
    if len(lines) != 1 or not lines[0].startswith("ssmcheck: internal error, please report: "):
        return fails + [f"stderr is not one internal-error line: {out.stderr[-300:]!r}"]
    crash = lines[0].split(": ", 2)[2]
    text = open(crash, encoding="utf-8").read() if os.path.isfile(crash) else ""
    if "Traceback" not in text or "injected fault" not in text:
        fails.append(f"the crash file {crash} does not hold the traceback")
    return fails


def check_eye_in_hand(ctx: CaseContext) -> list[str]:
    """A camera on the arm: the cloud in link1's own frame, where the human point 0.3 m ahead of
    the tip's tangent is the constant (0.5, 0.3, 0) (link1 turns about z at the base). Placed by
    the forward kinematics at each cloud's stamp it is the base-frame point of the hand case:
    the hand utilisation at every cloud stamp; a stale joint state there makes it unverifiable."""
    plan = base_plan(frame="link1", cloud=lambda t: (np.array([[0.5, H, 0.0]]), np.array([3])))
    fails = check_hand_numbers(ctx.verify([write_log(ctx.path("run.mcap"), plan)], write_cell(ctx)), plan)
    stale = dataclasses.replace(plan, state_rate=2)  # states 0.5 s apart: none within max_state_age
    run = ctx.verify([write_log(ctx.path("stale.mcap"), stale)], write_cell(ctx), tag="stale")
    return fails + expect_exit(run, 3)


CASES = [
    Case(
        "eye_in_hand",
        ("SSM-REQ-065",),
        "a cloud in a moving link's frame, placed by forward kinematics at its stamp: hand numbers",
        check_eye_in_hand,
    ),
    Case(
        "massless_body",
        ("SSM-REQ-080", "SSM-REQ-122"),
        "a moving link without mass: an error unless assume_massless names it",
        check_massless_body,
    ),
    Case(
        "zero_velocity_driver",
        ("SSM-REQ-081", "SSM-REQ-122"),
        "velocity 0 on a moving arm: an input error; velocity_from_positions gives the hand numbers",
        check_zero_velocity_driver,
    ),
    Case(
        "degrees_log",
        ("SSM-REQ-082", "SSM-REQ-122"),
        "joint positions in degrees: an input error with a degrees hint",
        check_degrees_log,
    ),
    Case(
        "fixed_joint_contradicted",
        ("SSM-REQ-083", "SSM-REQ-122"),
        "fixed_joints j2 = 0 against a logged 0.5 rad: an input error",
        check_fixed_joint_contradicted,
    ),
    Case(
        "points_beyond_1_km",
        ("SSM-REQ-084", "SSM-REQ-055"),
        "points at 2 km and 1e160 m dropped and counted; the hand numbers of the real point",
        check_far_points,
    ),
    Case(
        "hostile_layouts",
        ("SSM-REQ-085", "SSM-REQ-122"),
        "a changing /tf_static, overlapping fields, a label key 03: exit 2",
        check_hostile_layouts,
    ),
    Case(
        "output_safety",
        ("SSM-REQ-086", "SSM-REQ-122"),
        "an output naming the input, two outputs on one file: refused, nothing written",
        check_output_safety,
    ),
    Case(
        "non_regular_files",
        ("SSM-REQ-087", "SSM-REQ-122"),
        "configuration and URDF from /dev/zero: refused at once",
        check_non_regular_files,
    ),
    Case(
        "outputs_on_stdout",
        ("SSM-REQ-104",),
        "--json - and --cycles - carry only their document on stdout",
        check_stdout_outputs,
    ),
    Case(
        "internal_error_exit_4",
        ("SSM-REQ-125",),
        "an injected bug exits 4 naming a crash file with the traceback",
        check_internal_error,
    ),
]

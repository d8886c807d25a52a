"""Validation cases of the 0.2.0 readers, report documents and fleet, with known outcomes.

Readers: the same messages in another storage, command type, URDF form or cloud layout must give
the hand numbers of cases_outputs (or the intact log's cycles table exactly). Report and fleet:
what the contract says is written, on logs whose verdicts are known (compliant, violating).
"""

from __future__ import annotations

import json
from pathlib import Path

from .baggen import write_rosbag1, write_rosbag2
from .cases_inputs import ARM, base_plan, violating_plan, write_cell
from .cases_outputs import check_hand_numbers, hand_utilisation
from .rosgen import stamp_ns, write_log
from .suite import Case, CaseContext, Verified, close, expect_exit, expect_one_error_line


def _same_cycles(a: Verified, b: Verified) -> bool:
    """The two cycles tables are equal but for the log column (and not empty)."""

    def strip(rows: list[dict[str, str]]) -> list[dict[str, str]]:
        return [{k: v for k, v in r.items() if k != "log"} for r in rows]

    return bool(a.rows) and strip(a.rows) == strip(b.rows)


def check_other_storages(ctx: CaseContext) -> list[str]:
    """The log as rosbag2 sqlite3, as sqlite3 with per-message zstd and as a ROS 1 bag: the hand
    numbers at every cloud and the MCAP log's cycles table exactly."""
    plan = base_plan()
    log, cell = write_log(ctx.path("run.mcap"), plan), write_cell(ctx)
    ref = ctx.verify([log], cell, tag="mcap")
    fails = check_hand_numbers(ref, plan)
    for tag, path in (
        ("db3", write_rosbag2(log, ctx.path("db3"))),
        ("zstd", write_rosbag2(log, ctx.path("zstd"), per_message_zstd=True)),
        ("ros1", write_rosbag1(log, ctx.path("run.bag"))),
    ):
        run = ctx.verify([path], cell, tag=tag)
        fails += [f"{tag}: {f}" for f in check_hand_numbers(run, plan)]
        if not _same_cycles(ref, run):
            fails.append(f"{tag}: the cycles table differs from the MCAP log's")
    return fails


def check_array_command(ctx: CaseContext) -> list[str]:
    """The command as std_msgs/Float64MultiArray (1 rad/s, command_joints = ["j1"]). It has no
    header: its time is its log time, 0.5 ms after each state stamp, so the first cloud (at 0 s)
    holds no command yet (unverifiable, exit 3) and every later cloud the hand numbers. Without
    command_joints: an error naming the key."""
    plan = base_plan(command_array=True)
    log = write_log(ctx.path("array.mcap"), plan)
    topics = 'human_cloud = "/human/points"\ncommand_joints = ["j1"]'
    run = ctx.verify([log], write_cell(ctx, human_cloud=topics, name="cell_a.toml"))
    fails = expect_exit(run, 3)
    first, *later = [r for r in run.rows if r["stamp_ns"] in {str(stamp_ns(t)) for t in plan.cloud_times()}]
    if first["status"] != "unverifiable" or "command" not in first["reason"]:
        fails.append(f"the first cloud, before any command, is {first['status']}: {first['reason']!r}")
    if len(later) != 10 or any(r["status"] != "ok" for r in later):
        return fails + [f"{len(later)} later cloud cycles, statuses {sorted({r['status'] for r in later})}"]
    for row in later:
        fails += close(f"utilisation at {row['t']} s", float(row["utilisation"]), hand_utilisation())
    bare = ctx.verify([log], write_cell(ctx, name="cell_b.toml"), tag="bare")
    return fails + expect_one_error_line(bare.outcome, ["command_joints"])


_XACRO_HEAD = (
    '<robot name="planar_arm" xmlns:xacro="http://www.ros.org/wiki/xacro">\n'
    '  <xacro:include filename="$(find armdesc)/props.xacro"/>'
)


def check_xacro(ctx: CaseContext) -> list[str]:
    """The arm as a .xacro whose mass comes from $(find armdesc)/props.xacro, the package found
    through [robot] package_paths: the hand numbers of the plain URDF."""
    (ctx.path("armdesc")).mkdir()
    ctx.write(
        "armdesc/props.xacro",
        '<?xml version="1.0"?>\n<robot xmlns:xacro="http://www.ros.org/wiki/xacro">\n'
        '  <xacro:property name="m1" value="2.0"/>\n</robot>\n',
    )
    text = (
        ARM.urdf().replace('<robot name="planar_arm">', _XACRO_HEAD).replace('value="2.0"', 'value="${m1}"')
    )
    ctx.write("arm.urdf.xacro", text)
    cell = write_cell(ctx, urdf='urdf = "arm.urdf.xacro"\npackage_paths = { armdesc = "armdesc" }')
    plan = base_plan()
    return check_hand_numbers(ctx.verify([write_log(ctx.path("run.mcap"), plan)], cell), plan)


def check_unlabelled(ctx: CaseContext) -> list[str]:
    """Clouds without a label field: an input error naming [cloud] unlabelled; with unlabelled =
    "upper_arm" every point is that region: the hand numbers."""
    plan = base_plan(labelled=False)
    log = write_log(ctx.path("run.mcap"), plan)
    fails = expect_one_error_line(ctx.verify([log], write_cell(ctx), tag="a").outcome, ["unlabelled"])
    cell = write_cell(ctx, extra='\n[cloud]\nunlabelled = "upper_arm"', name="cell_b.toml")
    return fails + check_hand_numbers(ctx.verify([log], cell), plan)


ASSESSOR = "A. Assessor <b>&"


def check_title_block_pdf(ctx: CaseContext) -> list[str]:
    """--assessor/--site/--reference on the title block (escaped) and --pdf: DIR/report.pdf."""
    log, rep = write_log(ctx.path("run.mcap"), base_plan()), ctx.path("rep")
    extra = ("--report", str(rep), "--assessor", ASSESSOR, "--site", "Cell 7", "--reference", "RA-2026-01")
    fails = expect_exit(ctx.verify([log], write_cell(ctx), *extra, "--pdf"), 0)
    html = (rep / "index.html").read_text(encoding="utf-8") if (rep / "index.html").is_file() else ""
    for needle in ("A. Assessor &lt;b&gt;&amp;", "Cell 7", "RA-2026-01"):
        if needle not in html:
            fails.append(f"the report's title block does not show {needle!r}")
    if "<b>&" in html:
        fails.append("the assessor's name is not escaped")
    pdf = rep / "report.pdf"
    if not pdf.is_file() or not pdf.read_bytes().startswith(b"%PDF"):
        fails.append("no DIR/report.pdf (needs Chromium on PATH)")
    return fails


def check_evidence(ctx: CaseContext) -> list[str]:
    """A violating log's report: DIR/evidence holds a PNG snapshot and an evidence MCAP per
    violation interval; the evidence MCAP verified again is a violation (exit 1)."""
    log, cell, rep = write_log(ctx.path("fast.mcap"), violating_plan()), write_cell(ctx), ctx.path("rep")
    fails = expect_exit(ctx.verify([log], cell, "--report", str(rep)), 1)
    ev = rep / "evidence"
    pngs, mcaps = sorted(ev.glob("*.png")), sorted(ev.glob("*.mcap"))
    if not pngs or not mcaps or not all(p.read_bytes().startswith(b"\x89PNG") for p in pngs):
        return fails + [f"evidence folder holds {sorted(p.name for p in ev.glob('*'))}"]
    return fails + expect_exit(ctx.verify([mcaps[0]], cell, tag="evidence"), 1)


def _fleet(ctx: CaseContext, src: Path, out: str) -> tuple[list[str], dict]:
    args = ["fleet", str(src), "-o", str(ctx.path(out)), "--cache", str(ctx.path("cache"))]
    res = ctx.runner([*args, "--workers", "1", "--no-reports", "--quiet"])
    fails = expect_exit(res, 1)
    path = ctx.path(out) / "fleet.json"
    return fails, json.loads(path.read_text()) if path.is_file() else {}


def check_fleet(ctx: CaseContext) -> list[str]:
    """A folder with a compliant and a violating log and their cell: fleet.json exit_status 1, one
    entry each, the violating one first; a re-run takes both from the cache; a changed
    configuration (stopping_time) takes none."""
    src = ctx.path("cell")
    src.mkdir()
    sub = CaseContext(src, ctx.runner)
    write_log(src / "ok.mcap", base_plan())
    write_log(src / "fast.mcap", violating_plan())
    cell = write_cell(sub)
    fails, doc = _fleet(ctx, src, "out1")
    recs = doc.get("recordings", [])
    if doc.get("exit_status") != 1 or [r.get("exit_status") for r in recs] != [1, 0]:
        fails.append(f"fleet statuses {doc.get('exit_status')}, {[r.get('exit_status') for r in recs]}")
    more, again = _fleet(ctx, src, "out2")
    if again.get("run", {}).get("cache_hits") != 2:
        more.append(f"an unchanged re-run took {again.get('run', {}).get('cache_hits')} of 2 from the cache")
    cell.write_text(cell.read_text().replace("stopping_time = 0.25", "stopping_time = 0.24"))
    last, changed = _fleet(ctx, src, "out3")
    if changed.get("run", {}).get("cache_hits") != 0:
        last.append("a changed configuration was answered from the cache")
    return fails + more + last


CASES = [
    Case(
        "other_storages",
        ("SSM-REQ-062", "SSM-REQ-050"),
        ".db3, per-message zstd .db3 and ROS 1 .bag: the hand numbers, the MCAP cycles",
        check_other_storages,
    ),
    Case(
        "float64_array_command",
        ("SSM-REQ-063",),
        "a Float64MultiArray command in command_joints order: the hand numbers",
        check_array_command,
    ),
    Case(
        "xacro_description",
        ("SSM-REQ-022",),
        "a .xacro with $(find pkg) through package_paths: the hand numbers",
        check_xacro,
    ),
    Case(
        "unlabelled_clouds",
        ("SSM-REQ-064", "SSM-REQ-122"),
        "clouds without a label field: an error, or every point the [cloud] unlabelled region",
        check_unlabelled,
    ),
    Case(
        "title_block_and_pdf",
        ("SSM-REQ-133", "SSM-REQ-130"),
        "--assessor/--site/--reference escaped on the title block; --pdf writes report.pdf",
        check_title_block_pdf,
    ),
    Case(
        "evidence_files",
        ("SSM-REQ-134", "SSM-REQ-121"),
        "a violation's evidence PNG and MCAP; the evidence MCAP re-verifies as a violation",
        check_evidence,
    ),
    Case(
        "fleet_and_cache",
        ("SSM-REQ-140", "SSM-REQ-141", "SSM-REQ-121"),
        "fleet.json worst first; unchanged re-run from the cache; a changed config is not",
        check_fleet,
    ),
]

"""Validation cases on the tool's outputs and commands: verdict, determinism, several logs,
report, Rerun recording, inspect, limits, simulate, and a real process's exit status."""

from __future__ import annotations

import hashlib
import json
import math
import re
from importlib import resources

from . import damage
from .cases_inputs import base_plan, violating_plan, write_cell
from .robots import region_constant
from .rosgen import write_log
from .suite import Case, CaseContext, expect_exit, expect_one_error_line, subprocess_runner


def check_several_logs(ctx: CaseContext) -> list[str]:
    """compliant + not verifiable + violating -> 1 (one verdict each); plus a damaged one -> 2."""
    cell = write_cell(ctx)
    ok = write_log(ctx.path("ok.mcap"), base_plan())
    stale = write_log(ctx.path("stale.mcap"), base_plan(skip_state=lambda t: 0.43 < t < 0.57))
    fast = write_log(ctx.path("fast.mcap"), violating_plan())
    run = ctx.verify([ok, stale, fast], cell)
    fails = expect_exit(run, 1)
    got = [r["exit_status"] for r in run.verdict["recordings"]] if run.verdict else []
    if got != [0, 3, 1]:
        fails.append(f"per-recording statuses {got}, expected [0, 3, 1]")
    cut = damage.truncate(
        write_log(ctx.path("intact.mcap"), base_plan(duration=3.0)), ctx.path("cut.mcap"), 0.6
    )
    return fails + expect_exit(ctx.verify([ok, fast, cut], cell, tag="_2"), 2)


def check_determinism(ctx: CaseContext) -> list[str]:
    """Two runs and a --jobs 2 run, each in its own folder: byte-identical cycles CSV and verdict
    JSON (the folder's name aside; with --jobs 2 the recorded command line aside)."""
    log = write_log(ctx.path("run.mcap"), base_plan(duration=3.0))
    cell = write_cell(ctx)
    fails: list[str] = []
    outputs = []
    for tag, extra in (("run1", ()), ("run2", ()), ("jobs2", ("--jobs", "2"))):
        sub = CaseContext(ctx.path(tag), ctx.runner)
        sub.workdir.mkdir()
        fails += expect_exit(sub.verify([log], cell, *extra), 0)
        # the verdict records the command line, whose output paths name the folder
        verdict = sub.path("verdict.json").read_bytes().replace(f"{sub.workdir}/".encode(), b"OUT/")
        outputs.append((verdict, sub.path("cycles.csv").read_bytes()))
    if outputs[1] != outputs[0]:
        fails.append("a second run gave other bytes")
    if outputs[2][1] != outputs[0][1]:
        fails.append("--jobs 2 gave another cycles table")
    if {**json.loads(outputs[2][0]), "command": None} != {**json.loads(outputs[0][0]), "command": None}:
        fails.append("--jobs 2 gave another verdict")
    return fails


def check_verdict(ctx: CaseContext) -> list[str]:
    """The verdict validates against the shipped schema and carries the evidence."""
    import jsonschema

    log = write_log(ctx.path("run.mcap"), base_plan())
    cell = write_cell(ctx)
    run = ctx.verify([log], cell)
    fails = expect_exit(run, 0)
    if run.verdict is None:
        return fails + ["no verdict written"]
    schema = json.loads(
        resources.files("ssmcheck.report").joinpath("templates/verdict.schema.json").read_text()
    )
    errors = [e.message for e in jsonschema.Draft202012Validator(schema).iter_errors(run.verdict)]
    fails += [f"verdict invalid: {m}" for m in errors[:3]]
    rec = run.verdict["recordings"][0]
    sha = hashlib.sha256(log.read_bytes()).hexdigest()
    if [f["sha256"] for f in rec["files"]] != [sha]:
        fails.append(f"file SHA-256 {rec['files']} is not the log's {sha}")
    for key in (
        "config_sha256",
        "model",
        "counts",
        "worst_cycle",
        "violations",
        "unverifiable",
        "assumptions",
    ):
        if key not in rec:
            fails.append(f"the recording has no {key!r}")
    if "versions" not in json.dumps(run.verdict["tool"]) and not run.verdict.get("dependencies"):
        fails.append("no tool or dependency versions")
    if run.verdict["exit_status"] != 0 or rec["exit_status"] != 0:
        fails.append("exit_status in the verdict is not 0")
    return fails


HOSTILE = "<img src=x onerror=1>&"


def check_report(ctx: CaseContext) -> list[str]:
    """--report: one inert, self-contained index.html that escapes the log's name."""
    log = write_log(
        ctx.path(f"{HOSTILE}.mcap"),
        violating_plan(),
    )
    run = ctx.verify([log], write_cell(ctx), "--report", str(ctx.path("report")))
    fails = expect_exit(run, 1)
    index = ctx.path("report") / "index.html"
    if not index.is_file():
        return fails + ["no index.html written"]
    html = index.read_text(encoding="utf-8")
    if re.search(r"<script", html, re.I):
        fails.append("the report holds a <script>")
    if re.search(r"""(src|href)\s*=\s*["']?(https?:)?//""", html, re.I) or "@import" in html:
        fails.append("the report loads something from the network")
    if HOSTILE in html:
        fails.append("the log's name is not HTML-escaped")
    sha = hashlib.sha256(log.read_bytes()).hexdigest()
    for needle in (sha, "Annex A", "pressure", "SSM", "PFL"):
        if needle not in html:
            fails.append(f"the report does not state {needle!r}")
    return fails


def check_rrd(ctx: CaseContext) -> list[str]:
    log = write_log(ctx.path("run.mcap"), base_plan())
    rrd = ctx.path("run.rrd")
    fails = expect_exit(ctx.verify([log], write_cell(ctx), "--rrd", str(rrd)), 0)
    if not rrd.is_file() or rrd.stat().st_size < 1000 or not rrd.read_bytes().startswith(b"RRF"):
        fails.append("no Rerun recording (RRF header) written")
    return fails


def first_peak_stamp(rows: list[dict[str, str]]) -> int | None:
    """The stamp [ns] of the first violation interval's highest utilisation (first of ties)."""
    best: tuple[float, int] | None = None
    for row in rows:
        if row["status"] != "violation":
            if best is not None:
                break
            continue
        u = float(row["utilisation"])
        if best is None or u > best[0]:
            best = (u, int(row["stamp_ns"]))
    return None if best is None else best[1]


def check_rrd_opening(ctx: CaseContext) -> list[str]:
    """`ssmcheck open REC.rrd --screenshot` on a violating log's recording: the headless viewer
    reports its cursor at the cycles table's first peak stamp, paused; the screenshot is a PNG."""
    rrd, png = ctx.path("run.rrd"), ctx.path("open.png")
    run = ctx.verify([write_log(ctx.path("run.mcap"), violating_plan())], write_cell(ctx), "--rrd", str(rrd))
    fails = expect_exit(run, 1)
    out = ctx.runner(["open", str(rrd), "--screenshot", str(png)])
    fails += expect_exit(out, 0)
    want = first_peak_stamp(run.rows)
    if f"(stamp {want} ns on stamp), paused" not in out.stdout:
        fails.append(f"opened {out.stdout.strip()!r} {out.stderr.strip()!r}; the first peak is at {want} ns")
    if not png.is_file() or not png.read_bytes().startswith(b"\x89PNG\r\n\x1a\n"):
        fails.append("no PNG screenshot written")
    return fails


def check_inspect(ctx: CaseContext) -> list[str]:
    log = write_log(ctx.path("run.mcap"), base_plan(duration=3.0))
    cut = damage.truncate(log, ctx.path("cut.mcap"), 0.6)
    fails = expect_exit(ctx.runner(["inspect", str(log)]), 0)
    return fails + expect_exit(ctx.runner(["inspect", str(cut)]), 2)


def check_limits(ctx: CaseContext) -> list[str]:
    """`limits --region upper_arm --mass 2 --stopping-time 0.25`: every row d/T_s + C sqrt(1/m)."""
    out = ctx.runner(["limits", "--region", "upper_arm", "--mass", "2", "--stopping-time", "0.25"])
    fails = expect_exit(out, 0)
    c, _ = region_constant("upper_arm")
    rows = [ln.split() for ln in out.stdout.splitlines() if re.match(r"^\s*\d+\.\d+(\s+\d+\.\d+){3}\s*$", ln)]
    if len(rows) < 5:
        return fails + [f"no table of allowed speeds in {out.stdout[:300]!r}"]
    for d, ssm, pfl, comb in ([float(x) for x in r] for r in rows):
        want = (d / 0.25, c * math.sqrt(1 / 2), d / 0.25 + c * math.sqrt(1 / 2))
        if any(abs(g - w) > 6e-5 for g, w in zip((ssm, pfl, comb), want, strict=True)):
            fails.append(f"d = {d}: {ssm}, {pfl}, {comb}; by hand {want}")
    return fails


def check_simulate(ctx: CaseContext) -> list[str]:
    """A simulated log without a fault verifies compliant with the cell written beside it."""
    log = ctx.path("sim.mcap")
    fails = expect_exit(
        ctx.runner(["simulate", "-o", str(log), "--scenario", "handover", "--duration", "2"]), 0
    )
    if fails:
        return fails
    return expect_exit(ctx.verify([log], ctx.path("sim.toml")), 0)


def check_process(ctx: CaseContext) -> list[str]:
    """A real `python -m ssmcheck verify` process on a damaged log: exit 2, one line, no traceback."""
    cut = damage.truncate(
        write_log(ctx.path("intact.mcap"), base_plan(duration=3.0)), ctx.path("cut.mcap"), 0.6
    )
    out = subprocess_runner(["verify", str(cut), "--config", str(write_cell(ctx)), "--quiet"])
    return expect_one_error_line(out, ["cut.mcap", "damaged"])


CLI_CASES = [
    Case(
        "several_logs",
        ("SSM-REQ-103",),
        "three logs: one verdict each, the most severe status; a damaged one wins",
        check_several_logs,
    ),
    Case(
        "deterministic_outputs",
        ("SSM-REQ-102",),
        "two runs and --jobs 2: byte-identical verdict and cycles",
        check_determinism,
    ),
    Case(
        "verdict_evidence",
        ("SSM-REQ-101",),
        "the verdict validates against its schema and carries SHA-256, hashes, counts",
        check_verdict,
    ),
    Case(
        "report_inert",
        ("SSM-REQ-130", "SSM-REQ-131"),
        "the report: no script, no network, escaped log name, states what was verified",
        check_report,
    ),
    Case("rerun_recording", ("SSM-REQ-132",), "--rrd writes a Rerun recording", check_rrd),
    Case(
        "rerun_opening",
        ("SSM-REQ-135",),
        "ssmcheck open: the viewer's cursor at the first violation's peak, paused (needs Vulkan)",
        check_rrd_opening,
    ),
    Case("inspect", ("SSM-REQ-105",), "inspect: 0 on an intact log, 2 on a truncated one", check_inspect),
    Case(
        "limits_by_hand",
        ("SSM-REQ-106",),
        "limits: the allowed speeds of upper_arm at 2 kg, 0.25 s, by hand",
        check_limits,
    ),
    Case(
        "simulate_compliant",
        ("SSM-REQ-107",),
        "a simulated handover without a fault verifies compliant",
        check_simulate,
    ),
    Case(
        "real_process_exit",
        ("SSM-REQ-122",),
        "a damaged log through a real process: exit 2, one line, no traceback",
        check_process,
    ),
]

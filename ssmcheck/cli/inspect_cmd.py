"""`ssmcheck inspect LOG [--config CELL] [--json]`: log sanity, like `mcap doctor`."""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

import click

from ..status import ExitStatus
from . import MAX_CHUNK_OPT, apply_max_chunk, guarded, main


def _t(ns: int | None, t0: int | None) -> str:
    return "" if ns is None or t0 is None else f"{(ns - t0) / 1e9:.3f}"


def _f(v: Any, fmt: str = ".3f") -> str:
    return "" if v is None else format(v, fmt)


def _render(report: Any) -> None:
    from rich.console import Console
    from rich.markup import escape
    from rich.table import Table

    # piped or redirected: no 80-column cut (rich's default off a terminal) of topic names
    con = Console(highlight=False, width=None if sys.stdout.isatty() else 1000)
    con.print(f"[bold]{escape(report.log)}[/bold]")
    if report.storage:
        con.print(f"  storage {escape(report.storage)}, read by {escape(report.reader)}")
    for f in report.files:
        sha = f"sha256 {f['sha256'][:16]}…  " if f.get("sha256") else ""
        con.print(
            f"  file {escape(f['path'])}  {f['size']} bytes  {sha}"
            f"{'indexed' if f['indexed'] else 'not indexed'}"
        )
    lt = report.log_time
    if lt:
        con.print(f"  log time {lt['start_ns']} .. {lt['end_ns']} ns ({lt['duration_s']:.3f} s)")
    t0 = lt.get("start_ns") if lt else None
    table = Table(
        "topic",
        "schema",
        "encoding",
        "count",
        "rate [Hz]",
        "period mean/std/max [s]",
        "errors",
        title="topics",
    )
    for t in report.topics:
        period = "/".join(_f(t[k], ".4f") for k in ("period_mean_s", "period_std_s", "period_max_s"))
        table.add_row(
            escape(t["topic"]),
            escape(t["schema"] or "(schemaless)"),
            escape(f"{t['message_encoding']}/{t['schema_encoding']}"),
            str(t["count"]),
            _f(t["rate_hz"], ".2f"),
            period,
            str(t["decode_errors"] or ""),
        )
    con.print(table)
    for topic, lists in report.joint_names.items():
        for names in lists:
            con.print(f"  joints on {escape(topic)}: {escape(', '.join(names))}")
    for topic, frames in report.cloud_frames.items():
        pts = report.cloud_points.get(topic, {})
        con.print(
            f"  cloud {escape(topic)}: frames {escape(', '.join(frames))}; points {pts.get('points', 0)}, "
            f"non-finite {pts.get('non_finite', 0)}, empty clouds {pts.get('empty_clouds', 0)}"
        )
    for topic, hist in report.labels.items():
        con.print(f"  labels on {escape(topic)}: " + ", ".join(f"{k}: {v}" for k, v in hist.items()))
    for e in report.static_frames:
        con.print(f"  static frame {escape(e['parent'])} -> {escape(e['child'])}")
    for g in report.gaps:
        con.print(
            f"  [yellow]{g['kind']}[/yellow] on {escape(g['topic'])}: {g['duration_s']:.3f} s at "
            f"t = {_t(g['start_ns'], t0)} s"
        )
    if report.config:
        _render_config(con, report.config, escape)
    for n in report.notes:
        con.print(f"  note: {escape(n)}")
    for p in report.problems:
        con.print(f"  [red]problem[/red]: {escape(p)}")
    con.print(
        "[green]sane[/green]"
        if report.exit_status == ExitStatus.COMPLIANT
        else "[red]not sane (exit 2)[/red]"
    )


def _render_config(con: Any, cfg: dict, escape: Any) -> None:
    for role, v in cfg["topics"].items():
        con.print(f"  {role}: {escape(v['topic'])} {'present' if v['present'] else '[red]missing[/red]'}")
    for label, v in cfg["labels"].items():
        region = escape(str(v["region"])) if v["region"] else "[red]unmapped[/red] (not in [labels])"
        con.print(f"  label {label}: {v['points']} points -> {region}")
    robot = cfg.get("robot")
    if robot:
        for seg in robot.get("segments", []):
            if isinstance(seg, dict):
                how = "derived from the joint origins" if seg.get("derived") else "from the config"
                con.print(f"  segment {escape(str(seg.get('label')))} ({how})")
            else:
                con.print(f"  segment {escape(str(seg))}")
        for note in robot.get("notes", []):
            con.print(f"  robot note: {escape(str(note))}")
    cyc = cfg.get("cycles")
    if cyc and "cycles" in cyc:
        con.print(
            f"  cycles {cyc['cycles']}, unverifiable {cyc['unverifiable']} "
            f"(velocity checked: {cyc['velocity_source']})"
        )
        for r, n in cyc["reasons"].items():
            con.print(f"    {n} x {escape(r)}")
        for g in cyc["gaps"]:
            con.print(
                f"  [yellow]unverifiable interval[/yellow] {(g['end_ns'] - g['start_ns']) / 1e9:.3f} s: "
                f"{escape(g['reason'])}"
            )


@main.command("inspect")
@click.argument("log", type=click.Path(exists=True, path_type=Path))
@click.option(
    "--config",
    "config_path",
    type=click.Path(exists=True, dir_okay=False, path_type=Path),
    help="Cell configuration (TOML): adds topics, labels, segments, cycles and gaps.",
)
@click.option("--json", "as_json", is_flag=True, help="Print the report as JSON on stdout.")
@MAX_CHUNK_OPT
@guarded
def inspect_command(log: Path, config_path: Path | None, as_json: bool, max_chunk_mib: int | None) -> None:
    """Check that LOG (an .mcap file, a ROS 2 bag directory, a .db3 or a ROS 1 .bag) is sane.

    Exit status 0 when sane, 2 when unreadable or damaged.

    \b
    Examples:
      ssmcheck inspect run.mcap
      ssmcheck inspect run.mcap --config cell.toml          # also segments, labels, gaps
      ssmcheck inspect bag_dir/ --config cell.toml --json > inspect.json
    """
    from ..config import load_config
    from ..logs.inspect import inspect_log

    apply_max_chunk(max_chunk_mib)
    cfg = load_config(config_path) if config_path else None
    report = inspect_log([log], cfg)
    if as_json:
        click.echo(json.dumps(report.to_dict(), indent=2, default=str))
    else:
        _render(report)
    sys.exit(ExitStatus(report.exit_status))

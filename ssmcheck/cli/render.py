"""Terminal rendering shared by commands: progress bars and the verdict summary (rich)."""

from __future__ import annotations

import contextlib
import math
from collections.abc import Iterator
from typing import Any

import click

from ..report.verdict import VERDICT_TEXT


def expected_cycles(log: Any, topic: str) -> int | None:
    """Messages on `topic` (the cycles to come) from the MCAP summaries' statistics; None when
    a file has no statistics or the log cannot be opened (the audit then reports the error)."""
    from ..errors import SsmcheckError
    from ..logs.source import open_files

    try:
        _, files = open_files([log])
    except (SsmcheckError, OSError):
        return None
    total = 0
    for f in files:
        stats = f.summary.statistics if f.summary is not None else None
        if stats is None:
            return None
        ids = [c.id for c in f.summary.channels.values() if c.topic == topic]  # type: ignore[union-attr]
        total += sum(int(stats.channel_message_counts.get(i, 0)) for i in ids)
    return total or None


@contextlib.contextmanager
def progress_context(enabled: bool, label: str, total: int | None = None) -> Iterator[Any]:
    """A rich progress bar on stderr as a callback(n_done, total), or None when disabled.

    total: the expected count (e.g. expected_cycles) when the callback does not know it; a
    count that runs past it turns the bar indeterminate rather than wrong.
    """
    if not enabled:
        yield None
        return
    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

    with Progress(
        TextColumn("[bold]{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TextColumn("cycles"),
        TimeRemainingColumn(),
        console=Console(stderr=True),
        transient=True,
    ) as bar:
        known = total
        task = bar.add_task(label, total=known)

        def update(done: int, total: int | None) -> None:
            total = total if total is not None else known
            if total is not None and done > total:
                total = None
            if done % 64 == 0 or (total is not None and done >= total):
                bar.update(task, completed=done, total=total)

        yield update


def _fmt(x: Any, digits: int = 3) -> str:
    try:
        x = float(x)
    except (TypeError, ValueError):
        return str(x)
    if math.isnan(x):
        return "-"
    if math.isinf(x):
        return "inf"
    return f"{x:.{digits}f}"


def print_summary(results: list[Any], verdict: dict[str, Any]) -> None:
    """Cycles, ok, violations, unverifiable, worst utilisation (time, segment, region), verdict."""
    for result, rec in zip(results, verdict["recordings"]):
        status = int(rec["exit_status"])  # the verdict's: evidence can only make it stricter
        c, e = result.counts(), result.event_counts()
        click.echo(
            f"{result.name}: {c['cycles']} cycles (checked: {e['command']} commands, {e['state']} joint "
            f"states, {e['cloud']} clouds), {c['ok']} ok ({c['no_human']} without a human), "
            f"{c['violations']} violations, {c['unverifiable']} unverifiable, "
            f"{len(result.unverifiable)} unverifiable intervals"
        )
        if result.error:
            click.echo(f"  error: {result.error}")
        for d in result.info.damage:
            click.echo(f"  damage: {d}")
        w = result.worst_row()  # two columns and one row read, not the whole table (issue 17)
        if w is not None:
            click.echo(
                f"  worst utilisation {_fmt(w['utilisation'])} (delta {_fmt(w['delta'], 4)}) at "
                f"t = {_fmt(w['t'], 2)} s, segment {w['segment'] or '-'}, "
                f"body region {w['body_region'] or '-'}"
            )
        for v in result.violations[:5]:
            click.echo(
                f"  violation {_fmt(v.start_t, 2)}-{_fmt(v.end_t, 2)} s: peak {_fmt(v.peak_utilisation)} "
                f"on {v.segment} / {v.body_region}"
            )
        if len(result.violations) > 5:
            click.echo(f"  ... {len(result.violations) - 5} more violation intervals")
        click.echo(f"  verdict: {_word(status, bool(result.info.damage))} (exit {status})")
    if len(results) > 1:
        status = int(verdict["exit_status"])
        click.echo(f"overall: {_word(status, any(r.info.damage for r in results))} (exit {status})")


def _word(status: int, damaged: bool) -> str:
    """The verdict word; exit 2 says "INPUT ERROR" unless a file is damaged (a missing topic is
    not damage: the category words of the error lines, CONTRACT §1)."""
    if status == 2 and not damaged:
        return "INPUT ERROR"
    return VERDICT_TEXT.get(status, "?")
